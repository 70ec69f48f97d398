"""Which path `gcs flip` takes, said on stdout: onboard from a hover, refused with the reason, streamed at the
vehicle's own hover thrust (autopilot/gcs/flip_plan.py). Real SITL + daemon processes, lockstep; judged by the
SITL's truth and the daemon's GCS tlog."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest
import test_gcs_cli
from test_gcs_cli import Vehicle, fields

from autopilot.core.flip import DOUBLE_FLIP

import harness

T, WX = 0, 5  # truth columns (sitl/server/truth_log.py)
own_vehicle = test_gcs_cli.own_vehicle  # the fixture: a fresh SITL (lockstep, --speed 0) + daemon


def truth_rotation_deg(tmp: Path, col: int) -> float:
    a = np.loadtxt(tmp / "sitl_truth.csv", delimiter=",", skiprows=1)
    return math.degrees(float(np.sum(a[:, col]) * (a[1, T] - a[0, T])))


def test_flip_to_an_armed_hovering_vehicle_flies_the_onboard_flip_from_that_hover(
        own_vehicle: Vehicle) -> None:
    v = own_vehicle
    assert v.gcs("arm").returncode == 0
    assert v.gcs("takeoff", "5").returncode == 0
    r = v.gcs("flip", "--axis", "roll", "--turns", "1")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("flip path: onboard from the current hover"), r.stdout
    assert "FLIP: complete" in r.stderr and "Mode OFFBOARD" not in r.stderr  # nothing streamed from the ground
    assert truth_rotation_deg(v.tmp, WX) == pytest.approx(360.0, abs=10.0)
    f = fields(v.gcs("status").stdout)
    assert (f["armed"], f["landed"]) == ("no", "ON_GROUND")


def test_flip_to_an_armed_vehicle_that_is_not_hovering_is_refused_with_the_reason(
        own_vehicle: Vehicle) -> None:
    v = own_vehicle
    assert v.gcs("arm").returncode == 0
    r = v.gcs("flip", "--axis", "pitch", "--turns", "1")
    assert r.returncode == 4, (r.stdout, r.stderr)
    assert "armed but not hovering" in r.stderr and "on ground" in r.stderr, r.stderr
    assert "flip path" not in r.stdout
    f = fields(v.gcs("status").stdout)
    assert (f["armed"], f["landed"]) == ("yes", "ON_GROUND")  # nothing was sent: still there, still armed
    assert v.gcs("disarm").returncode == 0


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def test_the_streamed_flip_scales_its_thrust_by_the_vehicles_own_mpc_thr_hover(tmp_path: Path) -> None:
    """... and flies the vehicle's own flip size, FLIP_W_MAX and FLIP_RAMP_T, as the onboard flip does."""
    hover = 0.36  # not the default 0.33: the flow must have read it from the vehicle
    rate, ramp = 20.0, 0.25  # not the paper's 26 rad/s and 0.2 s
    sitl, sim_port = harness.start_sitl(tmp_path, seed=1, speed=1.0)  # the stream is paced by the wall clock
    procs = [sitl]
    try:
        gcs_port = harness.free_udp_port()
        procs.append(harness.start_daemon(tmp_path, sim_port, gcs_port, harness.free_udp_port()))
        sitl.wait_log("peer")
        v = Vehicle(gcs_port, tmp_path)
        assert v.gcs("param", "set", "MPC_THR_HOVER", str(hover)).returncode == 0
        assert v.gcs("param", "set", "FLIP_W_MAX", str(rate)).returncode == 0
        assert v.gcs("param", "set", "FLIP_RAMP_T", str(ramp)).returncode == 0
        r = v.gcs("flip", "--axis", "roll", "--turns", "1", "--stream")
    finally:
        for p in reversed(procs):
            p.stop()
    assert r.stdout.startswith("flip path: streamed from the ground"), (r.stdout, r.stderr)
    assert f"hover thrust MPC_THR_HOVER {hover:g}, rate {rate:g} rad/s, ramps {ramp:g} s" in r.stdout
    targets = [m for m in harness.read_tlog(tmp_path / "daemon_logs" / "gcs.tlog")
               if m.get_type() == "SET_ATTITUDE_TARGET"]
    assert max(m.body_roll_rate for m in targets) == pytest.approx(rate, rel=1e-6)
    thrusts = [m.thrust for m in targets]
    assert thrusts, "no setpoints streamed"
    assert thrusts[0] == f32(hover)  # the level pre-stream, before the rotation: exactly the hover thrust
    assert max(thrusts) == pytest.approx(DOUBLE_FLIP.thrust_elevation * hover, rel=1e-6)


def test_a_flip_past_the_vehicle_s_authority_is_refused_with_the_reason_and_it_keeps_hovering(
        own_vehicle: Vehicle) -> None:
    """Issue 14: 40 rad/s in 0.05 s is 800 rad/s^2, twice the paper vehicle's 390 on roll: refused in the
    COMMAND_ACK (the ground station's exit 4 and the reason); the vehicle stays armed and does not roll."""
    v = own_vehicle
    assert v.gcs("arm").returncode == 0
    assert v.gcs("takeoff", "5").returncode == 0
    r = v.gcs("flip", "--axis", "roll", "--turns", "1", "--rate-max", "40", "--ramp", "0.05")
    assert r.returncode == 4, (r.stdout, r.stderr)
    assert "needs 800 rad/s^2 on axis r" in r.stderr, r.stderr
    assert fields(v.gcs("status").stdout)["armed"] == "yes"
    assert abs(truth_rotation_deg(v.tmp, WX)) < 10.0
