"""`python -m autopilot.gcs` as a user runs it: a subprocess against real SITL + daemon processes on loopback.

Exit status is the contract: 0 done, 2 bad flags (argparse), 3 no vehicle,
4 refused (with the vehicle's reason), 5 a wait timed out.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from autopilot.params.defs import PARAM_DEFS

import harness

GCS_TIMEOUT_S = 120.0
NO_VEHICLE_TIMEOUT_S = 2.0
NO_VEHICLE_SLACK_S = 4.0  # interpreter start-up and imports on a loaded 2-vCPU machine


def run_gcs(port: int, *args: str, timeout_s: float = GCS_TIMEOUT_S) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "autopilot.gcs", "--port", str(port), *args], env=harness.env(),
                          cwd=harness.REPO, capture_output=True, text=True, timeout=timeout_s)


@dataclass
class Vehicle:
    gcs_port: int
    tmp: Path

    def gcs(self, *args: str) -> subprocess.CompletedProcess[str]:
        return run_gcs(self.gcs_port, *args)


def _start(tmp: Path) -> tuple[Vehicle, list[harness.Proc]]:
    sitl, sim_port = harness.start_sitl(tmp, seed=1)
    procs = [sitl]
    try:
        gcs_port = harness.free_udp_port()
        procs.append(harness.start_daemon(tmp, sim_port, gcs_port, harness.free_udp_port()))
        sitl.wait_log("peer")  # the SITL heard the daemon: samples flow
    except BaseException:
        for p in reversed(procs):
            p.stop()
        raise
    return Vehicle(gcs_port, tmp), procs


@pytest.fixture(scope="module")
def vehicle(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Vehicle]:
    """One SITL + daemon for the tests that leave the vehicle on the ground, disarmed, defaults restored."""
    v, procs = _start(tmp_path_factory.mktemp("gcs_cli"))
    try:
        yield v
    finally:
        for p in reversed(procs):
            p.stop()


@pytest.fixture
def own_vehicle(tmp_path: Path) -> Iterator[Vehicle]:
    """A fresh SITL + daemon for a test that flies."""
    v, procs = _start(tmp_path)
    try:
        yield v
    finally:
        for p in reversed(procs):
            p.stop()


def fields(stdout: str) -> dict[str, str]:
    """`status` prints `key  value` lines."""
    return {k: v.strip() for k, _, v in (line.partition(" ") for line in stdout.splitlines() if line.strip())}


# -- status and the vehicle's absence ------------------------------------------------------------------
def test_status_of_a_running_vehicle_exits_0_and_shows_its_state(vehicle: Vehicle) -> None:
    r = vehicle.gcs("status")
    assert r.returncode == 0, r.stderr
    f = fields(r.stdout)
    assert f["vehicle"] == "system 1, mode AUTO.LOITER"
    assert (f["armed"], f["landed"]) == ("no", "ON_GROUND")
    # The realistic vehicle's barometer has 5 cm of noise: at rest the altitude estimate is within a few cm.
    assert f["altitude"].endswith(" m") and abs(float(f["altitude"][:-2])) < 0.05, f["altitude"]
    # Level within the realistic IMU's noise (the printout has 0.1 deg steps).
    m = re.match(r"roll ([+-]\d+\.\d) pitch ([+-]\d+\.\d)", f["attitude"])
    assert m and abs(float(m[1])) <= 0.3 and abs(float(m[2])) <= 0.3, f["attitude"]


def test_status_without_a_vehicle_exits_3_within_the_timeout() -> None:
    t0 = time.monotonic()
    r = run_gcs(harness.free_udp_port(), "status", "--timeout", str(NO_VEHICLE_TIMEOUT_S))
    elapsed_s = time.monotonic() - t0
    assert r.returncode == 3, r.stderr
    assert "no vehicle" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert NO_VEHICLE_TIMEOUT_S <= elapsed_s < NO_VEHICLE_TIMEOUT_S + NO_VEHICLE_SLACK_S


# -- parameters -----------------------------------------------------------------------------------------
def test_param_set_of_a_valid_float_is_read_back_by_param_get(vehicle: Vehicle) -> None:
    before = vehicle.gcs("param", "get", "MPC_THR_HOVER").stdout.split()[-1]
    try:
        r = vehicle.gcs("param", "set", "MPC_THR_HOVER", "0.35")
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == "MPC_THR_HOVER 0.35"
        r = vehicle.gcs("param", "get", "MPC_THR_HOVER")
        assert (r.returncode, r.stdout.strip()) == (0, "MPC_THR_HOVER 0.35"), r.stderr
    finally:
        assert vehicle.gcs("param", "set", "MPC_THR_HOVER", before).returncode == 0


def test_param_set_of_an_int_travels_bytewise_and_is_read_back(vehicle: Vehicle) -> None:
    try:
        assert vehicle.gcs("param", "set", "COM_OBL_ACT", "1").returncode == 0
        assert vehicle.gcs("param", "get", "COM_OBL_ACT").stdout.strip() == "COM_OBL_ACT 1"
    finally:
        assert vehicle.gcs("param", "set", "COM_OBL_ACT", "0").returncode == 0


def test_out_of_range_param_set_exits_4_with_the_vehicles_reason(vehicle: Vehicle) -> None:
    before = vehicle.gcs("param", "get", "MPC_THR_HOVER").stdout.strip()
    r = vehicle.gcs("param", "set", "MPC_THR_HOVER", "5")
    assert r.returncode == 4
    last = r.stderr.strip().splitlines()[-1]
    assert "refused" in last and "max 0.9" in last, r.stderr
    assert vehicle.gcs("param", "get", "MPC_THR_HOVER").stdout.strip() == before


def test_a_fraction_for_an_int_param_exits_2_without_sending(vehicle: Vehicle) -> None:
    r = vehicle.gcs("param", "set", "COM_OBL_ACT", "0.5")
    assert r.returncode == 2 and "must be an integer" in r.stderr


def test_param_get_of_an_unknown_name_exits_4(vehicle: Vehicle) -> None:
    r = vehicle.gcs("param", "get", "NO_SUCH_PARAM")
    assert r.returncode == 4 and "no such parameter" in r.stderr


def test_param_list_prints_every_parameter_in_index_order(vehicle: Vehicle) -> None:
    r = vehicle.gcs("param", "list", "-q")
    assert r.returncode == 0, r.stderr
    assert [line.split()[0] for line in r.stdout.splitlines()] == [d.name for d in PARAM_DEFS]


# -- arming and modes -------------------------------------------------------------------------------------
def test_arm_then_disarm_exit_0_and_the_heartbeat_follows(vehicle: Vehicle) -> None:
    r = vehicle.gcs("arm")
    assert (r.returncode, r.stdout.strip()) == (0, "armed"), r.stderr
    assert fields(vehicle.gcs("status").stdout)["armed"] == "yes"
    r = vehicle.gcs("disarm")
    assert (r.returncode, r.stdout.strip()) == (0, "disarmed"), r.stderr
    assert fields(vehicle.gcs("status").stdout)["armed"] == "no"


def test_takeoff_when_disarmed_exits_4_and_says_so(vehicle: Vehicle) -> None:
    r = vehicle.gcs("takeoff", "3")
    assert r.returncode == 4 and "not armed" in r.stderr


def test_rates_when_disarmed_exits_4_and_says_so(vehicle: Vehicle) -> None:
    r = vehicle.gcs("rates", "0", "0", "0", "0.3", "--duration", "1")
    assert r.returncode == 4 and "not armed" in r.stderr


def test_offboard_without_a_setpoint_stream_exits_4_with_result_and_reason(vehicle: Vehicle) -> None:
    r = vehicle.gcs("mode", "OFFBOARD")
    assert r.returncode == 4
    assert "MAV_RESULT_DENIED" in r.stderr and "setpoint stream" in r.stderr


def test_mode_switch_waits_for_the_heartbeat_and_posctl_flies_as_altctl(vehicle: Vehicle) -> None:
    try:
        r = vehicle.gcs("mode", "POSCTL")
        assert (r.returncode, r.stdout.strip()) == (0, "mode ALTCTL"), r.stderr
    finally:
        assert vehicle.gcs("mode", "AUTO.LOITER").returncode == 0


# -- a short flight: takeoff, offboard rates, land --------------------------------------------------------
def test_takeoff_rates_and_land_each_exit_0_once_the_vehicle_did_it(own_vehicle: Vehicle) -> None:
    v = own_vehicle
    assert v.gcs("arm").returncode == 0
    r = v.gcs("takeoff", "3")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("hovering in AUTO.LOITER at")
    assert abs(float(r.stdout.split()[-2]) - 3.0) <= 0.3
    r = v.gcs("rates", "0", "0", "0.5", "0.33", "--duration", "0.5")
    assert r.returncode == 0, r.stderr
    assert "Mode OFFBOARD" in r.stderr and "now AUTO.LOITER" in r.stdout
    r = v.gcs("land")
    assert (r.returncode, r.stdout.strip()) == (0, "landed, disarmed"), r.stderr
    f = fields(v.gcs("status").stdout)
    assert (f["armed"], f["landed"]) == ("no", "ON_GROUND")


# -- flags ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, message", [
    (["flip", "--axis", "pitch", "--turns", "abc"], "argument --turns: turns: not a number: 'abc'"),
    (["flip", "--axis", "pitch", "--turns", "0"], "turns must be non-zero"),
    (["flip", "--axis", "yaw", "--turns", "1"], "argument --axis: invalid choice: 'yaw'"),
    (["flip", "--axis", "roll", "--turns", "0.2", "--rate-max", "50"], "shorter than the ramps"),
    (["flip", "--axis", "roll", "--turns", "1", "--ramp", "-1"], "ramp (s) must be in (0, 2]"),
    (["takeoff", "-5"], "takeoff altitude (m) must be in [0.5, 100]: '-5'"),
    (["mode", "SPORT"], "unknown mode 'SPORT'"),
    (["rates", "0", "0", "0", "1.5", "--duration", "1"], "thrust must be in [0, 1]"),
    (["rates", "0", "0", "0", "0.3"], "the following arguments are required: --duration"),
    (["param", "set", "MPC_THR_HOVER", "nan"], "value must be in"),
    (["status", "--timeout", "0"], "timeout must be in (0, 3600]"),
    (["--port", "70000", "status"], "port must be in [1, 65535]"),
])
def test_bad_flags_exit_2_with_argparse_message(argv: list[str], message: str) -> None:
    r = subprocess.run([sys.executable, "-m", "autopilot.gcs", *argv], env=harness.env(), cwd=harness.REPO,
                       capture_output=True, text=True, timeout=GCS_TIMEOUT_S)
    assert r.returncode == 2
    assert "usage: python -m autopilot.gcs" in r.stderr and message in r.stderr, r.stderr
