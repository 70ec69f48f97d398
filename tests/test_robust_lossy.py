"""Flights over a lossy sim link (sitl/server/lossy_link.py); the link's pieces alone are tests/test_lossy_link.py.

Every flight here is judged in simulated time (SimTimeLink): in the offline
loop (config/scenarios/double_flip_lossy_jitter.yaml) and over the real
protocol with the lockstep SITL, where most answers act a step or two late
as on the wall clock, but the same way every run whatever the machine's
load. On the wall clock only what load cannot change is judged: the daemon's
reports of the lost and reordered samples, on the ground. ``make fuzz``
flies the wall-clock sweep (python -m benchmarks.lossy).

COM_IMU_LOSS_T (50 ms) is a sensor-time gap: lost samples leave 4 ms gaps
and jitter none at all (time_usec is the sample's time, not its
arrival's), so only a real stall (25 samples in a row) trips it.
"""

from __future__ import annotations

import dataclasses
import json
import re
import statistics
from pathlib import Path

import numpy as np
import pytest

from benchmarks import lossy
from sitl.eval import offline
from sitl.eval.scenario import load_scenario

import harness

STEP_S = 0.002
WALL_LINK = ["--loss", "0.1", "--dup", "0.01", "--reorder", "0.05", "--link-seed", "1"]
IMU_REPORT = re.compile(r"IMU: (\d+) lost (\d+) reordered")
REPORTS = 3  # the daemon reports once a second


def test_lost_duplicated_and_reordered_samples_on_the_wall_clock_are_reported_by_the_daemon(tmp_path: Path) -> None:
    """Real datagrams on the wall clock, 10 % lost, 1 % duplicated and 5 % reordered each way: the daemon
    counts the samples that went missing or came out of order and says so once a second.

    A held-back HIL_SENSOR is overtaken by the next datagram, which is the next sample's ESC_STATUS (or the
    plant's BATTERY_STATUS), not its HIL_SENSOR: the daemon sees samples out of order only when that
    datagram is lost as well. At 1 % the three reports held one such sample, and the plant's battery
    reports, shifting the link's random draws, left none: 5 % gives a handful.

    On the ground: a daemon starved of the CPU can only add losses (its socket overflows), and on loopback
    only the link reorders, so the daemon cannot report more reordered samples than the link reordered or
    duplicated (a duplicated reordered sample arrives stale twice). Flights over loss are judged below, in
    simulated time: on the wall clock a daemon starved of the CPU mid-flip overflows its socket, and the
    samples it loses were counted as one 20 ms step each (a 1080 deg flip, once; the cause and the fix in
    lockstep: tests/test_flip_stall.py), or it disarms on the gap."""
    stats = tmp_path / "sitl.json"
    with harness.stack(tmp_path, speed=1.0, sitl_extra=["--no-lockstep", "--stats-json", str(stats), *WALL_LINK]) as s:
        g = s.gcs
        g.wait_vehicle()
        reports: list[str] = []
        while len(reports) < REPORTS:
            reports.append(g.recv("STATUSTEXT", cond=lambda m: m.text.startswith("IMU: ")).text)
            g.heartbeat()
    assert s.daemon.p.returncode == 0 and "Traceback" not in s.daemon.stderr(), s.daemon.stderr()
    counts = [IMU_REPORT.match(text) for text in reports]
    assert all(counts), reports
    lost, reordered = (sum(int(c[i]) for c in counts if c) for i in (1, 2))
    link = json.loads(stats.read_text())
    tx = link["tx"]
    assert lost > 0 and 0 < reordered <= tx["reordered"] + tx["duplicated"], (reports, tx)
    assert all(d["lost"] > 0 and d["duplicated"] > 0 and d["reordered"] > 0 for d in (tx, link["rx"])), link


LOSS_LINK = ["--loss", "0.1", "--link-seed", "1"]
# The tilt 2-3 s after is mostly the gyro's bias walk since take-off, which a hovering estimator cannot see
# (README): 1.51-1.64 deg over five flights without loss, 1.41-2.09 over 17 with it (either collective, 0.2 or
# 0.4 m g), where the arming falls in the IMU's noise stream moving from run to run. 2.0 failed one run in eight.
LOSS_LEVEL_DEG = 3.0


def test_the_double_flip_over_10pct_loss_in_simulated_time_ends_level_and_completes(tmp_path: Path) -> None:
    """10 % of the samples and 10 % of the answers lost, through the real protocol (lockstep SITL, daemon, GCS)
    in simulated time: the same flight whatever the machine's load."""
    r = lossy.lockstep_flight(tmp_path, LOSS_LINK)
    sl = r.sitl["sim_link"]
    assert sl["samples_lost"] > 0 and sl["answers_lost"] > 0, sl
    assert r.rotation_deg == pytest.approx(720.0, abs=10.0), lossy.line("lockstep", r)
    assert r.tilt_after_deg < LOSS_LEVEL_DEG, lossy.line("lockstep", r)
    assert r.complete and r.armed_at_end and r.min_altitude_m > 0.5, lossy.line("lockstep", r)
    assert not any("IMU stale" in t or "IMU lost" in t for t in r.statustexts), r.statustexts


STALL_AT_S = 8.0  # simulated time; the vehicle is above 1 m from ~2.5 s after arming
AFTER_STALL_S = 0.5  # flown on after it, so the truth log shows the motors off


def test_a_100ms_imu_stall_in_flight_triggers_the_imu_failsafe_motors_off(tmp_path: Path) -> None:
    """The lockstep SITL holds its samples back for 100 ms of simulated time while physics goes on (the IMU
    stalls): the daemon sees the gap in the samples' times, disarms, motors off from the next sample on.

    Lockstep at --speed 1: simulated time never runs ahead of the wall clock, so the vehicle, armed at
    about 1 s, flies well before the stall; and only the plant can make a gap, not a busy machine (on the
    wall clock a daemon starved for 0.3 s overflows its socket and sees a gap of its own)."""
    with harness.stack(tmp_path, speed=1.0, sitl_extra=["--stall-at", str(STALL_AT_S), "--stall-ms", "100"]) as s:
        g = s.gcs
        g.wait_vehicle()
        assert g.arm().result == 0
        assert g.command(lossy.M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0).result == 0
        text = g.recv("STATUSTEXT", timeout_s=STALL_AT_S + 30, cond=lambda m: "IMU stale" in m.text)
        assert text.severity == lossy.M.MAV_SEVERITY_CRITICAL
        assert "motors off" in text.text or "Disarmed" in text.text
        g.recv("HEARTBEAT", cond=lambda m: m.get_srcComponent() == 1
               and not m.base_mode & lossy.M.MAV_MODE_FLAG_SAFETY_ARMED)
        g.recv("ATTITUDE", cond=lambda m: m.time_boot_ms >= (STALL_AT_S + AFTER_STALL_S) * 1000)  # vehicle time
    a = np.loadtxt(s.truth_log, delimiter=",", skiprows=1)
    t = a[:, lossy.T]
    before = a[t < STALL_AT_S]
    assert before[-1, lossy.ARMED] == 1.0 and -before[-1, lossy.Z] > 1.0, "the vehicle was not flying"
    after = a[t > STALL_AT_S + 0.15]  # the gap is seen at the first sample after it: motors off from then
    assert len(after) >= 0.3 / STEP_S, len(after)
    assert np.all(after[:, lossy.M1:lossy.M1 + 4] == 0.0) and np.all(after[:, lossy.ARMED] == 0.0)


# --- 10 % loss + 2 ms jitter in simulated time ------------------------------------------------------------------

JITTER_SCENARIO = harness.SCENARIOS / "double_flip_lossy_jitter.yaml"
LEVEL_DEG = 5.0  # the issue: the double flip still ends within 5 deg of level
COMPLETE_TILT_DEG, COMPLETE_RATE_RAD_S = 3.0, 0.5  # what the daemon asks before it says "FLIP: complete"
LATE_MIN = 0.75  # at least this share of commands act a step late or more (wall clock: ~85 %)


WOBBLE_SEEDS = (1, 2, 3, 4, 5)
WOBBLING_MIN = 4  # of the five seeds: a limit cycle is chaotic, so one seed may land anywhere
SATURATED_S = 1.0  # median time the law sits at a torque bound, 5 s flight


def fly_jitter_offline(link_seed: int) -> offline.OfflineResult:
    scn = load_scenario(JITTER_SCENARIO)
    scn = dataclasses.replace(scn, spec=dataclasses.replace(scn.spec, link=dataclasses.replace(scn.spec.link,
                                                                                           seed=link_seed)))
    return offline.run_offline(scn, "adrc", record=False)


def slow_the_yaw_share_by_the_motor_lag_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """The old behaviour: the core's motor model without the rotors' drag coefficient."""
    make = offline.make_core

    def patched(s, controller):  # type: ignore[no-untyped-def]
        core = make(s, controller)
        core.set_motor_config(dataclasses.replace(core.motor_config, torque_coef_m=0.0))
        return core

    monkeypatch.setattr(offline, "make_core", patched)


@pytest.mark.parametrize("link_seed", WOBBLE_SEEDS)
def test_offline_double_flip_over_10pct_loss_and_2ms_jitter_ends_level_and_still(link_seed: int) -> None:
    """Each seed settles (not a limit cycle, so judged per seed): over link seeds 1-10 on an AMD EPYC the
    largest |w| from 2 s after the rotation was 0.07 rad/s and the tilt 0.04 deg, against limits of 0.5 and 3."""
    r = fly_jitter_offline(link_seed)
    lk, m = r.link, r.metrics
    assert lk is not None and lk.samples_lost > 0 and lk.answers_lost > 0
    assert lk.late_fraction() > LATE_MIN and lk.ages.get(2, 0) > 0, lk
    assert m.rotation_deg == pytest.approx(720.0, abs=10.0)
    assert m.tilt_after_settle_deg < COMPLETE_TILT_DEG < LEVEL_DEG, m
    assert m.rate_after_settle_rad_s < COMPLETE_RATE_RAD_S, m


def test_the_yaw_wobble_came_from_slowing_the_yaw_share_by_the_motor_lag_only(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The cause, on the same flights: without the rotors' drag coefficient the yaw share is slowed by the motor
    lag only (the old behaviour), the rotors' spin-up reaction makes the yaw loop ~5x too fast, and with the
    answers acting a step late it limit-cycles at the yaw torque bound after the flip.

    A limit cycle amplifies last-bit (libm) differences, so this is judged over five link seeds, with margin
    both ways. Measured over seeds 1-10 (AMD EPYC): largest |w| 2 s after the rotation 0.95-1.77 rad/s without
    the fix (<= 0.07 with it) against the daemon's "complete" limit of 0.5; time at a torque bound 2.63-2.78 s
    (<= 0.34 s with it) against 1 s."""
    slow_the_yaw_share_by_the_motor_lag_only(monkeypatch)
    runs = [fly_jitter_offline(seed).metrics for seed in WOBBLE_SEEDS]
    rates = [m.rate_after_settle_rad_s for m in runs]
    assert sum(w > COMPLETE_RATE_RAD_S for w in rates) >= WOBBLING_MIN, rates
    saturated = [m.saturation_time_s for m in runs]
    assert statistics.median(saturated) > SATURATED_S, saturated  # the law at its (yaw) bound after the flip


JITTER_LINK = ["--loss", "0.1", "--jitter-ms", "2", "--delay-ms", "0.4", "--link-seed", "1"]


AFTER_ROTATION_S = 3.0  # compared up to this long after the rotation: the GCS stops the run 3.5 s after FLIP: DONE


def steps_from_arming(truth: Path, t_s: float) -> int:
    """How many physics steps after arming ``t_s`` (a truth-log time) is: time is k x dt in the plant."""
    a = np.loadtxt(truth, delimiter=",", skiprows=1)
    return round((t_s - a[np.argmax(a[:, lossy.ARMED] == 1.0), lossy.T]) / STEP_S)


def armed_steps(truth: Path, n: int) -> list[str]:
    """The first ``n`` truth-log rows from arming, each row's time replaced by its step count from arming.

    Compared by step, not by time: the rows' times are sums that round differently for a different arming
    time, so a window ending at "rotation end + 3 s" held one row more in ~1 of 20 arming times."""
    rows = truth.read_text().splitlines()[1:]
    first = next(i for i, r in enumerate(rows) if r.split(",")[lossy.ARMED] == "1")
    return [f"{k}," + r.split(",", 1)[1] for k, r in enumerate(rows[first:first + n])]


def test_the_double_flip_over_10pct_loss_and_2ms_jitter_in_simulated_time_ends_level_and_completes(
        tmp_path: Path) -> None:
    """Through the real protocol (lockstep SITL, daemon, GCS), the link impaired in simulated time: twice,
    the second flight identical to the first from arming on, so the outcome does not depend on the load.

    Identical up to 3 s after the rotation, while every row is armed: what comes after the GCS decides to
    stop (SIGTERM disarms the daemon at a wall-clock moment) is a race, not the flight."""
    # The idealised vehicle: noise-free before arming, so where arming falls in the sample stream (the
    # GCS's pace) leaves nothing behind; the realistic one's noise is indexed by sample. The realistic
    # vehicle flies the same link in the test above.
    ideal = ["--vehicle", str(harness.REPO / "config" / "vehicle_ideal.yaml")]
    flights = [lossy.lockstep_flight(tmp_path / name, JITTER_LINK + ideal) for name in ("a", "b")]
    for r in flights:
        sl = r.sitl["sim_link"]
        assert sl["samples_lost"] > 0 and sl["answers_lost"] > 0 and sl["late_fraction"] > LATE_MIN, sl
        assert r.rotation_deg == pytest.approx(720.0, abs=10.0), lossy.line("lockstep", r)
        assert r.tilt_after_deg < LEVEL_DEG, lossy.line("lockstep", r)
        assert r.complete and r.armed_at_end and r.min_altitude_m > 0.5, lossy.line("lockstep", r)
        assert not any("IMU stale" in t or "IMU lost" in t for t in r.statustexts), r.statustexts
    truths = [tmp_path / n / "sitl_truth.csv" for n in "ab"]
    n = min(steps_from_arming(p, r.flip_window_s[1]) for p, r in zip(truths, flights)) + round(
        AFTER_ROTATION_S / STEP_S)
    a, b = (armed_steps(p, n) for p in truths)
    assert len(a) == len(b) == n > 2000, (len(a), len(b), n)
    assert all(row.split(",")[lossy.ARMED] == "1" for row in a + b), "the compared rows reach the shutdown"
    differ = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
    assert differ is None, f"the flights differ from step {differ} after arming: {a[differ]} / {b[differ]}"
