"""``python -m sitl serve``: bad flags and files exit 2 naming the problem; the plant's codec, command sanitising and
truth log in process."""

from __future__ import annotations

import math
import random
import socket
import subprocess
import sys

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.codec import HilActuatorControls, encode_hil_actuator_controls
from sitl.server.hil_messages import HilCodec, motors_from
from sitl.server.truth_log import TruthLog

from sitl_helpers import ENV, EXIT_TIMEOUT_S, OFF, RATE_HZ, REPO, VEHICLE_FILE, G, airborne_scenario


def test_port_in_use_exits_2(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        r = subprocess.run([sys.executable, "-m", "sitl", "serve", "--port", str(busy.getsockname()[1])],
                           cwd=REPO, env=ENV, capture_output=True, text=True, timeout=EXIT_TIMEOUT_S)
    assert r.returncode == 2 and "cannot bind" in r.stderr and r.stdout == ""


BAD_FLAGS = [["--rate", "5"], ["--rate", "nan"], ["--speed", "-1"], ["--speed", "inf"], ["--duration", "0"],
             ["--duration", "nan"], ["--port", "70000"], ["--port", "x"], ["--truth-hz", "inf"], ["--seed", "-3"]]


@pytest.mark.parametrize("flags", BAD_FLAGS, ids=" ".join)
def test_bad_flags_exit_2(flags):
    r = subprocess.run([sys.executable, "-m", "sitl", "serve", *flags], cwd=REPO, env=ENV, capture_output=True,
                       text=True, timeout=EXIT_TIMEOUT_S)
    assert r.returncode == 2 and flags[0] in r.stderr and r.stdout == ""


@pytest.mark.parametrize("which", ["missing scenario", "unknown scenario key", "bad vehicle", "unwritable log"])
def test_bad_config_files_exit_2_naming_the_problem(tmp_path, which):
    bad = tmp_path / "bad.yaml"
    if which == "missing scenario":
        flags, needle = ["--scenario", str(tmp_path / "nope.yaml")], "nope.yaml"
    elif which == "unknown scenario key":
        bad.write_text("name: x\nwarp_drive: true\n")
        flags, needle = ["--scenario", str(bad)], "warp_drive"
    elif which == "bad vehicle":
        bad.write_text("mass_kg: -1\n")
        flags, needle = ["--vehicle", str(bad)], "mass_kg"
    else:
        bad.write_text("a file, not a directory\n")
        flags, needle = ["--truth-log", str(bad / "truth.csv")], "--truth-log"
    r = subprocess.run([sys.executable, "-m", "sitl", "serve", "--port", "0", *flags], cwd=REPO, env=ENV,
                       capture_output=True, text=True, timeout=EXIT_TIMEOUT_S)
    assert r.returncode == 2 and needle in r.stderr and r.stdout == ""


# -- pieces, in process ------------------------------------------------------------------------------------------

def act(controls, mode=128) -> HilActuatorControls:
    return HilActuatorControls(0, 1, 1, 0, tuple(controls) + (0.0,) * 12, mode, 1)


def test_motor_commands_are_sanitised():
    assert motors_from(act((0.5, 0.25, 1.0, 0.0))) == ((0.5, 0.25, 1.0, 0.0), True, False)
    assert motors_from(act((math.nan, math.inf, -math.inf, 0.5))) == ((0.0, 0.0, 0.0, 0.5), True, True)
    assert motors_from(act((2.0, -1.0, 1e30, -0.0))) == ((1.0, 0.0, 1.0, 0.0), True, False)
    assert motors_from(act((0.5,) * 4, mode=0)) == (OFF, False, False)
    assert motors_from(act((0.5,) * 4, mode=0x7F)) == (OFF, False, False)  # every flag but armed


def test_classify_takes_the_fast_path_and_falls_back_to_pymavlink():
    codec = HilCodec()
    frame = encode_hil_actuator_controls(3, 1, 1, 2000, [0.5] * 16, 128, 1)
    assert codec.classify(frame).actuator.controls[:4] == (0.5,) * 4
    mav = mavlink.MAVLink(None, 1, 1)
    msg = mavlink.MAVLink_hil_actuator_controls_message(2000, [0.25] * 16, 128, 1)
    v1 = bytes(msg.pack(mav, force_mavlink1=True))
    assert codec.classify(v1).actuator.controls[:4] == (0.25,) * 4
    assert codec.classify(frame + v1).actuator.controls[:4] == (0.25,) * 4  # two frames: the last wins
    heartbeat = bytes(mav.heartbeat_encode(2, 12, 0, 0, 3).pack(mav))
    assert (codec.classify(heartbeat).valid, codec.classify(heartbeat).actuator) == (True, None)
    for junk in (b"", b"\xfd\x01", frame[:-1], bytes(100), random.Random(5).randbytes(200)):
        assert codec.classify(junk).valid is False
    assert codec.classify(heartbeat).valid  # no parser state leaks from the junk


def test_truth_log_flushes_whole_rows_once_a_second_and_on_close(tmp_path):
    from autopilot.params.vehicle_file import default_vehicle
    from sitl.plant.dynamics import ground_state

    now = [0.0]
    path = tmp_path / "t.csv"
    log = TruthLog(path, clock=lambda: now[0])
    state = ground_state(default_vehicle())
    log.row(0.0, state, OFF, False)
    log.row(0.002, state, OFF, False)
    assert path.read_text().count("\n") == 1  # header only: rows wait for the flush
    now[0] = 1.0
    log.row(0.004, state, (0.5, 0.5, 0.5, 0.5), True)
    text = path.read_text()
    assert text.count("\n") == 4 and text.endswith("0.5,0.5,0.5,0.5,1,1,0.0,0.0,0.0\n")
    log.row(0.006, state, OFF, False)
    log.close()
    assert path.read_text().count("\n") == 5


def test_a_ground_start_keeps_the_scenarios_attitude_and_an_airborne_one_hovers(tmp_path):
    from sitl.server.config import ServeConfig
    from sitl.server.plant_setup import plant_from_config

    tilted = tmp_path / "tilted.yaml"
    tilted.write_text(f"name: tilted\nvehicle: {VEHICLE_FILE}\n"
                      f"controller_config: {REPO / 'config' / 'controller.yaml'}\n"
                      "start: {airborne: false, attitude_deg: [40, 0, 0]}\n")
    sim = plant_from_config(ServeConfig(scenario=tilted))
    assert sim.state.on_ground and sim.state.pos_ned_m == (0.0, 0.0, 0.0)
    imu = sim.sample()  # resting on a slope: gravity seen tilted by 40 deg about x
    assert imu.accel_m_s2 == pytest.approx((0.0, -G * math.sin(math.radians(40)), -G * math.cos(math.radians(40))))
    sim.advance(OFF)
    assert sim.state.on_ground and sim.state.vel_ned_m_s == (0.0, 0.0, 0.0)
    air = plant_from_config(ServeConfig(scenario=airborne_scenario(tmp_path, altitude_m=25.0)))
    assert air.state.pos_ned_m == (0.0, 0.0, -25.0) and not air.state.on_ground
    assert (air.n_steps, air.time_usec) == (2 * RATE_HZ, 0)
