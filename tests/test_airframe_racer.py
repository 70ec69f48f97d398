"""Issue 14 item 2 end to end: the 5" racer's file (wide X, Betaflight's motor order, 3-blade props, ESC
telemetry) given to both the SITL and the daemon, which take off, flip with the flip's defaults and land.
Real processes in lockstep; judged by the SITL's truth log, whose motor columns are by output index."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from test_gcs_cli import Vehicle, fields

import harness

RACER = harness.REPO / "config" / "vehicle_racer5.yaml"
T, WY, Z, ON_GROUND = 0, 6, 10, 19  # truth columns t, wy, z (NED), on_ground (sitl/server/truth_log.py)


def truth(tmp: Path) -> np.ndarray:
    return np.loadtxt(tmp / "sitl_truth.csv", delimiter=",", skiprows=1)


def test_the_racer_takes_off_flips_twice_and_lands_on_its_own_file(tmp_path: Path) -> None:
    sitl, sim_port = harness.start_sitl(tmp_path, seed=1, extra=["--vehicle", str(RACER)])
    procs = [sitl]
    try:
        gcs_port = harness.free_udp_port()
        procs.append(harness.start_daemon(tmp_path, sim_port, gcs_port, harness.free_udp_port(),
                                          ["--vehicle", str(RACER)]))
        sitl.wait_log("peer")
        v = Vehicle(gcs_port, tmp_path)
        assert v.gcs("arm").returncode == 0
        r = v.gcs("takeoff", "4")
        assert r.returncode == 0, r.stderr
        r = v.gcs("flip", "--axis", "pitch", "--turns", "2")  # the onboard flip, then AUTO.LAND
        assert r.returncode == 0, r.stderr
        assert "FLIP: complete" in r.stderr, r.stderr
        f = fields(v.gcs("status").stdout)
        assert (f["armed"], f["landed"]) == ("no", "ON_GROUND")
    finally:
        for p in reversed(procs):
            p.stop()
    # Read once the SITL has exited: while it runs, its buffered log can lag the flight.
    a = truth(tmp_path)
    dt = float(a[1, T] - a[0, T])
    turning = np.flatnonzero(np.abs(a[:, WY]) > 1.0)
    assert math.degrees(float(np.sum(a[:, WY])) * dt) == pytest.approx(720.0, abs=10.0)  # the only rotation
    # Hovering at 4 m (NED z is down) for the 1.5 s before the flip's climb (FLIP_ELEV_T 0.5 s) began.
    start = turning[0] - int(0.5 / dt)
    assert np.all(np.abs(-a[start - int(1.5 / dt):start, Z] - 4.0) < 0.3)
    rotation = a[turning[0]:turning[-1] + int(1.0 / dt)]  # the rotation and the second after it
    assert float(np.min(-rotation[:, Z])) > 1.0  # never near the ground
    assert a[-1, ON_GROUND] == 1.0
