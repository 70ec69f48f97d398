"""`python -m autopilot.gcs flip` end to end, judged by the SITL's ground truth, not by the daemon's telemetry.

Each flight is a fresh SITL (seed 1) + daemon; the GCS arms, takes off to
5 m, flips, hovers, lands. The truth log (one row per 2 ms physics step)
gives the rotation (sum of body rate x dt over the whole run, so the level
recovery's correction counts), the altitude margin and the final state.
The onboard flip runs inside the control loop, so lockstep at --speed 0
is fine; the streamed flip is paced by the GCS's wall clock, so its SITL
runs at --speed 1, and what the vehicle did with the rates is judged against
the rates as it had them, in its own time (the daemon's flight record).
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from sitl.eval.flight_report import load_csv

import harness

GCS_TIMEOUT_S = 120.0
SIM_DURATION_S = 90.0  # fixed simulated length for the byte-identity runs: the flow disarmed at 28 s (armed at 9 s)
FAST_RATE_RAD_S = 2.0  # |w| above this on the flip axis marks the rotation
ELEVATION_MARGIN_S = 1.0  # the climb before the rotation belongs to the flip window
RECOVERY_S = 2.0  # ... and so does the recovery after it
LEVEL_FROM_S, LEVEL_TO_S = 1.0, 2.0  # after the rotation: tilt checked over this window
MIN_ALTITUDE_M = 0.5
LEVEL_TOLERANCE_DEG = 2.0
LANDED_ALTITUDE_M = 0.1
# truth columns (sitl/server/truth_log.py)
T, QW, QX, QY, QZ, WX, WY, WZ, Z, ARMED = 0, 1, 2, 3, 4, 5, 6, 7, 10, 18


@dataclass
class Flight:
    gcs: subprocess.CompletedProcess[str]
    status: subprocess.CompletedProcess[str]
    truth_path: Path
    truth: np.ndarray


def fly(tmp: Path, *flip_args: str, speed: float = 0.0, sim_duration_s: float | None = None,
        vehicle: str | None = None) -> Flight:
    """One flight; the SITL's default vehicle (config/vehicle.yaml, the realistic one) unless ``vehicle``."""
    extra = ["--duration", str(sim_duration_s)] if sim_duration_s is not None else []
    if vehicle is not None:
        extra += ["--vehicle", str(harness.REPO / vehicle)]
    sitl, sim_port = harness.start_sitl(tmp, seed=1, speed=speed, extra=extra)
    procs = [sitl]
    try:
        gcs_port = harness.free_udp_port()
        procs.append(harness.start_daemon(tmp, sim_port, gcs_port, harness.free_udp_port()))
        sitl.wait_log("peer")  # the SITL heard the daemon: samples flow
        cmd = [sys.executable, "-m", "autopilot.gcs", "--port", str(gcs_port)]
        gcs = subprocess.run([*cmd, "flip", *flip_args], env=harness.env(), cwd=harness.REPO, capture_output=True,
                             text=True, timeout=GCS_TIMEOUT_S)
        status = subprocess.run([*cmd, "status"], env=harness.env(), cwd=harness.REPO, capture_output=True,
                                text=True, timeout=GCS_TIMEOUT_S)
        if sim_duration_s is not None:
            assert sitl.wait(GCS_TIMEOUT_S) == 0, sitl.stderr()
    finally:
        for p in reversed(procs):
            p.stop()
    path = tmp / "sitl_truth.csv"
    return Flight(gcs, status, path, np.loadtxt(path, delimiter=",", skiprows=1))


def tilt_deg(a: np.ndarray) -> np.ndarray:
    """Angle between body z and NED down, deg."""
    return np.degrees(np.arccos(np.clip(1.0 - 2.0 * (a[:, QX] ** 2 + a[:, QY] ** 2), -1.0, 1.0)))


def check_flight(f: Flight, rate_col: int, expected_deg: float, tolerance_deg: float) -> None:
    """The flow exited 0, rotated as asked, kept its altitude margin, came back level, landed, disarmed."""
    assert f.gcs.returncode == 0, f.gcs.stderr
    a = f.truth
    t = a[:, T]
    dt_s = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    rotation_deg = math.degrees(float(np.sum(a[:, rate_col] * dt_s)))
    assert rotation_deg == pytest.approx(expected_deg, abs=tolerance_deg)
    fast = np.flatnonzero(np.abs(a[:, rate_col]) > FAST_RATE_RAD_S)
    assert fast.size, "no rotation in the truth log"
    t_start, t_end = t[fast[0]], t[fast[-1]]
    window = (t >= t_start - ELEVATION_MARGIN_S) & (t <= t_end + RECOVERY_S)
    assert float(np.min(-a[window, Z])) > MIN_ALTITUDE_M
    level = (t >= t_end + LEVEL_FROM_S) & (t <= t_end + LEVEL_TO_S)
    assert float(np.max(tilt_deg(a[level]))) < LEVEL_TOLERANCE_DEG
    assert -a[-1, Z] < LANDED_ALTITUDE_M and a[-1, ARMED] == 0.0
    assert f.status.returncode == 0 and re.search(r"^armed\s+no$", f.status.stdout, re.M), f.status.stdout
    printed = re.search(r"rotation ([+-]\d+) deg", f.gcs.stdout)
    assert printed and float(printed.group(1)) == pytest.approx(expected_deg, abs=tolerance_deg), f.gcs.stdout


@pytest.fixture(scope="module")
def onboard_pitch_runs(tmp_path_factory: pytest.TempPathFactory) -> list[Flight]:
    """Onboard double pitch flip, lockstep at --speed 0, a fixed simulated length: run lazily, cached."""
    return []


def onboard_pitch(runs: list[Flight], tmp_path_factory: pytest.TempPathFactory, n: int,
                  vehicle: str | None = None) -> list[Flight]:
    while len(runs) < n:
        runs.append(fly(tmp_path_factory.mktemp("onboard_pitch"), "--axis", "pitch", "--turns", "2",
                        sim_duration_s=SIM_DURATION_S, vehicle=vehicle))
    return runs[:n]


def test_onboard_double_pitch_flip_rotates_720_deg_and_lands(onboard_pitch_runs: list[Flight],
                                                             tmp_path_factory: pytest.TempPathFactory) -> None:
    (f,) = onboard_pitch([], tmp_path_factory, 1)  # the realistic vehicle
    check_flight(f, WY, 720.0, 10.0)
    assert "FLIP: complete, level" in f.gcs.stderr


def armed_segment(text: str) -> list[str]:
    """Truth-log rows from arming to the end of the flight, the time column made relative.

    The script arms whenever it gets round to it, but before that the vehicle rests on the
    ground, disarmed, noise-free (the idealised vehicle): every row is the same. From arming on, the onboard
    sequence runs on the vehicle's clock, so these rows must match to the last bit.
    """
    rows = text.splitlines()[1:]
    cols = [r.split(",") for r in rows]
    armed = [i for i, c in enumerate(cols) if c[ARMED] == "1"]
    first, last = armed[0], armed[-1]
    t0 = float(cols[first][T])
    return [repr(round(float(c[T]) - t0, 6)) + "," + ",".join(c[1:]) for c in cols[first:last + 1]]


def test_onboard_flip_with_the_same_seed_gives_bit_identical_truth_logs(
        onboard_pitch_runs: list[Flight], tmp_path_factory: pytest.TempPathFactory) -> None:
    # The idealised vehicle: its IMU is noise-free, so the samples before arming (as many as the script's
    # pace makes them) leave nothing behind. The realistic one's noise stream is indexed by sample, so where
    # arming falls in it depends on that pace, and two flights differ from arming on.
    a, b = onboard_pitch(onboard_pitch_runs, tmp_path_factory, 2, vehicle="config/vehicle_ideal.yaml")
    assert a.gcs.returncode == 0 and b.gcs.returncode == 0
    sa, sb = armed_segment(a.truth_path.read_text()), armed_segment(b.truth_path.read_text())
    assert len(sa) > 1000
    differ = next((i for i, (x, y) in enumerate(zip(sa, sb)) if x != y), None)
    assert sa == sb, f"armed flights differ from row {differ} of {len(sa)} / {len(sb)}"


STREAM_ATTEMPTS = 3
PACE_TOLERANCE_DEG = 20.0  # the streamed rates as the vehicle had them, against eq 14's 720 deg
FOLLOW_TOLERANCE_DEG = 10.0  # the true rotation over those rates against their integral (~2 deg measured)
OFFBOARD = 6  # PX4 main mode
STEP_S = 0.002


@dataclass
class Stream:
    """The streamed rotation as the vehicle had it, in its own time (flight record), and what it did (truth)."""
    received_deg: float  # integral of the streamed w_d over the rotation, in vehicle time
    true_deg: float  # the true rotation over the same stretch of vehicle time (0.2 s either side)
    duration_s: float


def streamed(f: Flight) -> Stream:
    rec = load_csv(f.truth_path.parent / "daemon_logs" / "flight_record.csv")
    main = np.round(rec["mode"] / 65536.0).astype(np.int64) % 256
    rates = (main == OFFBOARD) & (np.abs(rec["wdy"]) > 0.01)  # the first such run: the rotation's rates
    assert rates.any(), "no streamed rates in the flight record"
    i0 = int(np.argmax(rates))
    i1 = i0 + int(np.argmin(rates[i0:])) if not rates[i0:].all() else len(rates)
    t0, t1 = float(rec["t_s"][i0]), float(rec["t_s"][i1 - 1]) + STEP_S
    t = f.truth[:, T]
    near = (t >= t0 - 0.2) & (t < t1 + 0.2)
    return Stream(math.degrees(float(np.sum(rec["wdy"][i0:i1])) * STEP_S),
                  math.degrees(float(np.sum(f.truth[near, WY])) * STEP_S), t1 - t0)


def test_streamed_double_pitch_flip_rotates_720_deg_and_lands(tmp_path: Path) -> None:
    """The GCS streams eq 14 by its wall clock (100 Hz), the vehicle flies by its own (lockstep at --speed 1).

    The vehicle follows the rates it got, in its own time, on every flight (judged below). That they add up
    to 720 deg needs the stream to arrive at the pace it was sent: with two CPU hogs beside the suite the
    plant once ran 25 % slower than real time during the flip (331 ms behind in 1.3 s), so the vehicle had
    the trajectory's rates for less of its own time, got 485 deg, and fell 5 m. Such a flight (told by the
    flight record, in vehicle time) is flown again; the last one is judged whatever happened."""
    for attempt in range(STREAM_ATTEMPTS):
        run_dir = tmp_path / f"try{attempt}"
        run_dir.mkdir()
        f = fly(run_dir, "--axis", "pitch", "--turns", "2", "--stream", speed=1.0)
        s = streamed(f)
        assert abs(s.true_deg - s.received_deg) < FOLLOW_TOLERANCE_DEG, s  # whatever the pace
        if abs(s.received_deg - 720.0) < PACE_TOLERANCE_DEG:
            break
    check_flight(f, WY, 720.0, 20.0)
    assert "Mode OFFBOARD" in f.gcs.stderr


def test_onboard_roll_back_flip_rotates_minus_360_deg_about_x_and_lands(tmp_path: Path) -> None:
    f = fly(tmp_path, "--axis", "roll", "--turns", "-1")
    check_flight(f, WX, -360.0, 10.0)
