"""The double flip with the IMU stalled in the middle of its TOP phase (issue 14 item 3), judged by the SITL's truth.

Through the real processes (lockstep SITL, daemon, GCS; benchmarks/lossy.py ``lockstep_flight``): the SITL
holds its samples back for --stall-ms of simulated time while the plant flies on with the command it holds
(sitl/server/lockstep.py). --stall-after-arming counts --stall-at from arming, and from arming on a flight
on the ideal vehicle is the same every run, so the stall falls at the same point of the flip whatever the
machine's load; each test checks by the truth that it did (26 rad/s, the TOP phase, 6.23-6.51 s after arming).

Before the fix the commander's 20 ms clamp on the control step was all the time the attitude estimate, q_d,
the flip's clock and its rotation count advanced across a gap, while the vehicle went on turning: measured
on these flights, 737.9 deg for a 30 ms stall (17.9 deg tilted after), 761.7 deg for 46 ms (41.7 deg
tilted, down to 0.02 m), and with COM_IMU_LOSS_T raised to 0.5 s, 1084.3 deg for 260 ms: the 242 ms
not counted at 26 rad/s is the whole extra turn of the wall clock's "1080 deg once". Each said
"FLIP: complete, level".
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks import lossy

import harness

IDEAL = ["--vehicle", str(harness.REPO / "config" / "vehicle_ideal.yaml")]
# The idealised vehicle flies the paper-reading collective while rotating, as its scenarios do. The realistic
# default, 0.4 m g (params/defs.py, docs/method.md), leaves the 262 ms stall's vehicle 2.75 deg tilted 2-3 s after
# (0.2: 0.88, 0.3: 1.44, 0.5: 4.96): what the attitude estimate misses across the blind turn grows with the
# collective held through it (measured, not yet explained).
IDEAL_PARAMS = {"FLIP_THR_FRAC": 0.2}
TOP_RATE_RAD_S = 26.0
IN_TOP_RAD_S = 1.0  # the truth's pitch rate when the stall starts, from 26: the stall is in TOP
COMPLETE_DEG = 10.0  # FLIP: complete is said within this of the command
LEVEL_DEG = 2.0  # 2-3 s after the rotation (measured 0.00-0.88)
CLEARANCE_M = 1.0  # flip_fit's: the flip starts at 3 m and measured lowest 1.85-2.91 m
OVER_DEG = 30.0  # the over-rotation abort's margin: never a turn too many


def stalled_flight(tmp: Path, at_s: float, ms: float, params: dict[str, float] | None = None) -> lossy.LossyFlight:
    """The double flip from 3 m, the IMU stalled for ``ms`` from ``at_s`` after arming (checked in TOP)."""
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "params.yaml").write_text("".join(f"{k}: {v}\n" for k, v in {**IDEAL_PARAMS, **(params or {})}.items()))
    extra = ["--params", str(tmp / "params.yaml")]
    r = lossy.lockstep_flight(tmp, ["--stall-at", str(at_s), "--stall-after-arming", "--stall-ms", str(ms), *IDEAL],
                              extra)
    a = np.loadtxt(tmp / "sitl_truth.csv", delimiter=",", skiprows=1)
    armed = a[np.argmax(a[:, lossy.ARMED] == 1.0), lossy.T]
    first = np.argmax(a[:, lossy.T] >= armed + at_s - 1e-9)
    assert abs(a[first, lossy.WY] - TOP_RATE_RAD_S) < IN_TOP_RAD_S, f"the stall was not in TOP: {a[first]}"
    assert r.sitl["stalled_samples"] == pytest.approx(ms / 2.0, abs=1), r.sitl
    return r


@pytest.mark.parametrize("at_s", [6.26, 6.44])  # early and late in TOP, the 30 ms inside it
def test_a_30ms_imu_stall_mid_top_is_counted_and_the_double_flip_turns_720(tmp_path: Path, at_s: float) -> None:
    """A 30-32 ms gap, longer than the 20 ms control step but one the flip can trust (under 42.3 ms): the
    vehicle turned on at 26 rad/s and the daemon counted it. Measured 720.0 deg, level within 0.04 deg."""
    r = stalled_flight(tmp_path, at_s, 30.0)
    assert r.rotation_deg == pytest.approx(720.0, abs=COMPLETE_DEG), lossy.line("stall", r)
    assert r.complete and r.tilt_after_deg < LEVEL_DEG, lossy.line("stall", r)
    assert r.armed_at_end and r.min_altitude_m > CLEARANCE_M, lossy.line("stall", r)
    assert not any("aborted" in t or "IMU stale" in t for t in r.statustexts), r.statustexts


def test_an_imu_stall_mid_top_too_long_to_trust_aborts_the_flip_and_the_vehicle_recovers_level(
        tmp_path: Path) -> None:
    """46 ms of stall (a 48 ms gap): past what the count can be trusted for on this pitch axis (42.3 ms), short
    of the IMU-stale failsafe (50 ms). The flip is aborted with the reason and the vehicle levels the nearest
    way: measured at +399 of +720 counted, 363.6 deg in all, level, lowest 2.91 m."""
    r = stalled_flight(tmp_path, 6.35, 46.0)
    assert r.rotation_deg < 720.0 + OVER_DEG, lossy.line("stall", r)
    turns = round(r.rotation_deg / 360.0)
    assert r.rotation_deg == pytest.approx(360.0 * turns, abs=COMPLETE_DEG), lossy.line("stall", r)
    assert r.tilt_after_deg < LEVEL_DEG and r.armed_at_end, lossy.line("stall", r)
    assert r.min_altitude_m > CLEARANCE_M, lossy.line("stall", r)
    aborted = [t for t in r.statustexts if t.startswith("FLIP: aborted, IMU gap 48 ms")]
    assert aborted and not r.complete, r.statustexts


def test_a_260ms_imu_stall_mid_top_the_failsafe_lets_through_aborts_the_flip_and_never_turns_1080(
        tmp_path: Path) -> None:
    """COM_IMU_LOSS_T at 0.5 s lets a 262 ms gap through to the flip, a whole turn at 26 rad/s: aborted,
    leveled the nearest way (measured 719.7 deg, lowest 1.85 m), where it used to turn 1084.3 deg."""
    r = stalled_flight(tmp_path, 6.30, 260.0, {"COM_IMU_LOSS_T": 0.5})
    assert r.rotation_deg < 720.0 + OVER_DEG, lossy.line("stall", r)
    assert r.tilt_after_deg < LEVEL_DEG and r.min_altitude_m > CLEARANCE_M, lossy.line("stall", r)
    assert any(t.startswith("FLIP: aborted, IMU gap 26") for t in r.statustexts), r.statustexts
    assert not r.complete and r.armed_at_end, r.statustexts
