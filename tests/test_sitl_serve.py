"""``python -m sitl serve`` as a real process on real UDP: the sim link's contract, seen by a controller.

The test plays the daemon with a raw socket and pymavlink (an independent
encoder/decoder from the plant's fast codec). Every wait is on a message
with a generous timeout; nothing is asserted on wall time.
"""

from __future__ import annotations

import csv
import math
import os
import random
import re
import select
import signal
import socket
import struct
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink_fast import HilActuatorControls, encode_hil_actuator_controls
from autopilot.vehicle import load_vehicle
from sitl.hil_messages import FIELDS_UPDATED, HilCodec, motors_from
from sitl.rotors import hover_command
from sitl.truth_log import COLUMNS, TruthLog

REPO = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(REPO)}
RECV_TIMEOUT_S = 5.0
STARTUP_TIMEOUT_S = 60.0
EXIT_TIMEOUT_S = 60.0
RATE_HZ = 500
STEP_US = 1_000_000 // RATE_HZ
G = 9.81
VEHICLE_FILE = REPO / "config" / "vehicle.yaml"
NOISY_VEHICLE_FILE = REPO / "config" / "vehicle_noisy.yaml"
HOVER = hover_command(load_vehicle(VEHICLE_FILE))
OFF = (0.0, 0.0, 0.0, 0.0)
EXPECTED_FIELDS = 0b1_1011_1111_1111  # accel, gyro, mag xyz; abs pressure; pressure alt; temperature


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def airborne_scenario(tmp_path: Path, altitude_m: float = 10.0, duration_s: float = 2.0) -> Path:
    path = tmp_path / "airborne.yaml"
    path.write_text(f"name: airborne\nduration_s: {duration_s}\nseed: 3\nvehicle: {VEHICLE_FILE}\n"
                    f"controller_config: {REPO / 'config' / 'controller.yaml'}\n"
                    f"start: {{airborne: true, altitude_m: {altitude_m}}}\n")
    return path


class Controller:
    """The daemon's side of the sim link: a UDP socket, pymavlink to parse and encode."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(RECV_TIMEOUT_S)
        self.plant = ("127.0.0.1", port)
        self.mav = mavlink.MAVLink(None, 1, 1)
        self.parser = mavlink.MAVLink(None)
        self.seen: Counter[str] = Counter()
        self.truth: list[mavlink.MAVLink_message] = []

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.plant)

    def heartbeat(self) -> None:
        self.send(bytes(self.mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0,
                                                  mavlink.MAV_STATE_STANDBY).pack(self.mav)))

    def next_sensor(self) -> mavlink.MAVLink_message:
        while True:
            data, _ = self.sock.recvfrom(4096)
            for msg in self.parser.parse_buffer(data) or []:
                kind = msg.get_type()
                self.seen[kind] += 1
                if kind == "HIL_STATE_QUATERNION":
                    self.truth.append(msg)
                elif kind == "HIL_SENSOR":
                    return msg

    def actuator(self, time_usec: int, motors, armed: bool = True) -> bytes:
        mode = mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0
        msg = self.mav.hil_actuator_controls_encode(time_usec, [*motors] + [0.0] * 12, mode, 1)
        self.mav.seq = (self.mav.seq + 1) & 0xFF
        return bytes(msg.pack(self.mav))

    def answer(self, sensor, motors, armed: bool = True) -> None:
        self.send(self.actuator(sensor.time_usec, motors, armed))

    def fly(self, n_steps: int, command=lambda sensor: OFF, armed: bool = True, first=None) -> list:
        """Answer HIL_SENSORs until ``n_steps`` distinct samples; resends are answered again (and deduplicated)."""
        samples = [] if first is None else [first]
        if first is not None:
            self.answer(first, command(first), armed)
        while len(samples) < n_steps:
            s = self.next_sensor()
            if not samples or s.time_usec != samples[-1].time_usec:
                samples.append(s)
            self.answer(s, command(s), armed)
        return samples

    def close(self) -> None:
        self.sock.close()


class Sitl:
    def __init__(self, proc: subprocess.Popen, port: int, stderr_path: Path) -> None:
        self.proc, self.port, self.stderr_path = proc, port, stderr_path
        self.controllers: list[Controller] = []

    def controller(self, heartbeat: bool = True) -> Controller:
        ctl = Controller(self.port)
        self.controllers.append(ctl)
        if heartbeat:
            ctl.heartbeat()
        return ctl

    def wait(self) -> int:
        return self.proc.wait(timeout=EXIT_TIMEOUT_S)

    def stderr(self) -> str:
        return self.stderr_path.read_text()

    def summary(self, key: str) -> int:
        m = re.search(rf"{key} (\d+)", self.stderr())
        assert m, self.stderr()
        return int(m[1])


@pytest.fixture
def sitl(tmp_path):
    """Start ``python -m sitl serve --port 0 --speed 0 ARGS``; every process is killed at the end."""
    started: list[Sitl] = []

    def start(*args: str) -> Sitl:
        err_path = tmp_path / f"sitl{len(started)}.stderr"
        with open(err_path, "w") as err:
            proc = subprocess.Popen([sys.executable, "-m", "sitl", "serve", "--port", "0", "--speed", "0", *args],
                                    cwd=REPO, env=ENV, stdout=subprocess.PIPE, stderr=err, text=True)
        s = Sitl(proc, 0, err_path)
        started.append(s)
        ready, _, _ = select.select([proc.stdout], [], [], STARTUP_TIMEOUT_S)
        line = proc.stdout.readline() if ready else ""
        m = re.fullmatch(r"SITL listening on 127\.0\.0\.1:(\d+)\n", line)
        assert m, f"no port line, got {line!r}; stderr:\n{err_path.read_text()}"
        s.port = int(m[1])
        return s

    yield start
    for s in started:
        for ctl in s.controllers:
            ctl.close()
        if s.proc.poll() is None:
            s.proc.kill()
        s.proc.wait(timeout=EXIT_TIMEOUT_S)
        s.proc.stdout.close()


def read_log(path: Path) -> list[dict[str, float]]:
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        assert tuple(reader.fieldnames) == COLUMNS
        return [{k: float(v) for k, v in row.items()} for row in reader]


# -- lockstep on the ground --------------------------------------------------------------------------------------

def test_ground_start_in_lockstep_rests_at_zero_altitude_and_exits_0_with_a_complete_log(sitl, tmp_path):
    log_path = tmp_path / "tmp" / "truth.csv"
    s = sitl("--duration", "2", "--truth-log", str(log_path))
    ctl = s.controller()
    samples = ctl.fly(2 * RATE_HZ)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(2 * RATE_HZ)]
    assert {m.fields_updated for m in samples} == {EXPECTED_FIELDS} == {FIELDS_UPDATED}
    for m in samples:  # at rest, level, not sinking: specific force (0, 0, -g), altitude 0
        assert (m.xacc, m.yacc) == (0.0, 0.0) and m.zacc == pytest.approx(-G, abs=1e-5)
        assert (m.xgyro, m.ygyro, m.zgyro) == (0.0, 0.0, 0.0)
        assert m.pressure_alt == 0.0 and m.abs_pressure == pytest.approx(1013.25, abs=1e-3)
        assert m.diff_pressure == 0.0
    rows = read_log(log_path)
    assert len(rows) == 2 * RATE_HZ
    assert [r["t"] for r in rows] == pytest.approx([k / RATE_HZ for k in range(2 * RATE_HZ)], abs=1e-12)
    assert all(r["z"] == 0.0 and r["vz"] == 0.0 and r["on_ground"] == 1 and r["armed"] == 1 for r in rows)
    assert len(ctl.truth) == 2 * RATE_HZ // 10  # --truth-hz 50 at 500 Hz: every 10th step
    assert all(t.alt == 0 and list(t.attitude_quaternion) == [1.0, 0.0, 0.0, 0.0] for t in ctl.truth)
    assert ctl.seen["HEARTBEAT"] >= 1


def test_airborne_hover_command_holds_altitude(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--scenario", str(airborne_scenario(tmp_path)), "--truth-log", str(log_path), "--truth-hz", "500")
    samples = s.controller().fly(2 * RATE_HZ, command=lambda _: (HOVER,) * 4)
    assert s.wait() == 0
    assert all(m.pressure_alt == pytest.approx(10.0, abs=1e-3) for m in samples)
    assert all(m.zacc == pytest.approx(-G, abs=1e-3) for m in samples)
    rows = read_log(log_path)
    assert len(rows) == 2 * RATE_HZ
    assert rows[-1]["z"] == pytest.approx(-10.0, abs=1e-3) and rows[-1]["on_ground"] == 0
    assert rows[-1]["m1"] == f32(HOVER)


def test_same_seed_gives_a_byte_identical_truth_log_and_another_seed_does_not(sitl, tmp_path):
    def altitude_hold(sensor):  # closes the loop on the noisy baro, so sensor noise shapes the truth
        u = HOVER + 0.02 * (10.0 - sensor.pressure_alt)
        return (u, u, u, u)

    logs = []
    for run, seed in enumerate(("7", "7", "8")):
        path = tmp_path / f"truth{run}.csv"
        s = sitl("--scenario", str(airborne_scenario(tmp_path, duration_s=1.0)), "--vehicle",
                 str(NOISY_VEHICLE_FILE), "--seed", seed, "--truth-log", str(path))
        s.controller().fly(RATE_HZ, command=altitude_hold)
        assert s.wait() == 0
        logs.append(path.read_bytes())
    assert logs[0] == logs[1]
    assert logs[0] != logs[2]


# -- hostile input -----------------------------------------------------------------------------------------------

def garbage_datagrams(rng: random.Random, ctl: Controller):
    valid = ctl.actuator(0, (1.0,) * 4)
    bad_crc = bytearray(valid)
    bad_crc[-1] ^= 0xFF
    kinds = [
        lambda: rng.randbytes(rng.randint(1, 300)),
        lambda: valid[:rng.randint(1, len(valid) - 1)],
        lambda: bytes(bad_crc),
        lambda: b"",
        lambda: bytes((0xFD, 255, 0, 0, 0, 1, 1, 93, 0, 0)) + rng.randbytes(20),
        lambda: b"\xfd" * 64,
    ]
    while True:
        yield rng.choice(kinds)()


def test_garbage_is_ignored_and_counted_and_non_finite_or_disarmed_commands_never_move_the_motors(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "1", "--truth-log", str(log_path))
    ctl = s.controller()
    junk = garbage_datagrams(random.Random(1234), ctl)
    phases = [((math.nan,) * 4, True), ((math.inf,) * 4, True), ((1.0,) * 4, False), ((-3.0,) * 4, True),
              ((math.nan, -math.inf, math.nan, math.inf), True)]
    per_phase = RATE_HZ // len(phases)
    samples, sent = [], 0
    while len(samples) < RATE_HZ:
        m = ctl.next_sensor()
        if not samples or m.time_usec != samples[-1].time_usec:
            samples.append(m)
        motors, armed = phases[(len(samples) - 1) // per_phase]
        ctl.send(next(junk))
        sent += 1
        ctl.answer(m, motors, armed)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(RATE_HZ)]  # garbage never steps
    rows = read_log(log_path)
    assert len(rows) == RATE_HZ
    assert all((r["m1"], r["m2"], r["m3"], r["m4"]) == OFF for r in rows)
    assert all(r["z"] == 0.0 and r["on_ground"] == 1 for r in rows)
    assert all((m.xgyro, m.ygyro, m.zgyro, m.pressure_alt) == (0.0, 0.0, 0.0, 0.0) for m in samples)
    assert s.summary("garbage") == sent
    assert s.summary("non-finite commands") >= 3 * per_phase  # the NaN, inf and mixed phases


def test_out_of_range_commands_are_clipped_to_full_throttle(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "0.1", "--truth-log", str(log_path))
    s.controller().fly(RATE_HZ // 10, command=lambda _: (7.0, 1.5, 1.0, 2.0))
    assert s.wait() == 0
    rows = read_log(log_path)
    assert all((r["m1"], r["m2"], r["m3"], r["m4"]) == (1.0, 1.0, 1.0, 1.0) for r in rows)
    assert rows[-1]["z"] < 0.0  # full throttle lifts off


# -- lifecycle ---------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_mid_run_exits_0_with_every_step_logged(sitl, tmp_path, signum):
    log_path = tmp_path / "truth.csv"
    s = sitl("--truth-log", str(log_path))  # the default scenario: an hour on the ground
    ctl = s.controller()
    ctl.fly(300)
    ctl.next_sensor()  # the 301st sample: step 300 has been taken and logged
    s.proc.send_signal(signum)
    assert s.wait() == 0
    rows = read_log(log_path)
    assert len(rows) == 300
    assert rows[-1]["t"] == pytest.approx(299 / RATE_HZ)


def test_a_silent_controller_gets_the_same_sample_resent_and_a_new_one_takes_over(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "0.2", "--truth-log", str(log_path))
    first = s.controller()
    first.fly(10)
    pending = first.next_sensor()  # not answered: the controller "crashed"
    resent = [first.next_sensor(), first.next_sensor()]
    assert [m.time_usec for m in resent] == [pending.time_usec] * 2 == [10 * STEP_US] * 2
    assert len({pending.get_seq(), *(m.get_seq() for m in resent)}) == 3  # fresh packets, same sample
    restarted = s.controller()  # a new socket: the plant answers the latest sender
    samples = restarted.fly(90)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(10, 100)]
    rows = read_log(log_path)
    assert len(rows) == 100  # resends never advance time
    assert [r["t"] for r in rows] == pytest.approx([k / RATE_HZ for k in range(100)], abs=1e-12)


def test_answering_both_a_sample_and_its_resend_steps_once(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "0.1", "--truth-log", str(log_path))
    ctl = s.controller()
    ctl.fly(5)
    pending = ctl.next_sensor()
    resent = ctl.next_sensor()
    assert resent.time_usec == pending.time_usec
    ctl.answer(pending, OFF)
    ctl.answer(resent, OFF)
    samples = ctl.fly(50 - 6)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(6, 50)]
    assert len(read_log(log_path)) == 50
    assert s.summary("duplicates") >= 1


def test_without_lockstep_time_runs_on_and_the_last_command_is_held(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--scenario", str(airborne_scenario(tmp_path, altitude_m=100.0, duration_s=3600.0)),
             "--no-lockstep", "--speed", "1", "--truth-log", str(log_path))
    ctl = s.controller()
    first = ctl.next_sensor()
    ctl.answer(first, (HOVER,) * 4)  # one command, then silence
    samples = [first] + [ctl.next_sensor() for _ in range(RATE_HZ)]
    s.proc.send_signal(signal.SIGTERM)
    assert s.wait() == 0
    times = [m.time_usec for m in samples]
    assert times == list(range(times[0], times[0] + STEP_US * len(times), STEP_US))
    rows = read_log(log_path)
    assert len(rows) >= RATE_HZ
    assert (rows[-1]["m1"], rows[-1]["m4"], rows[-1]["armed"]) == (f32(HOVER), f32(HOVER), 1)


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
    from sitl.plant import ground_state

    now = [0.0]
    path = tmp_path / "t.csv"
    log = TruthLog(path, clock=lambda: now[0])
    state = ground_state(None)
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
    from sitl.served_plant import SimPlant
    from sitl.serve_config import ServeConfig

    tilted = tmp_path / "tilted.yaml"
    tilted.write_text(f"name: tilted\nvehicle: {VEHICLE_FILE}\n"
                      f"controller_config: {REPO / 'config' / 'controller.yaml'}\n"
                      "start: {airborne: false, attitude_deg: [40, 0, 0]}\n")
    sim = SimPlant(ServeConfig(scenario=tilted))
    assert sim.state.on_ground and sim.state.pos_ned_m == (0.0, 0.0, 0.0)
    imu = sim.sample()  # resting on a slope: gravity seen tilted by 40 deg about x
    assert imu.accel_m_s2 == pytest.approx((0.0, -G * math.sin(math.radians(40)), -G * math.cos(math.radians(40))))
    sim.advance(OFF)
    assert sim.state.on_ground and sim.state.vel_ned_m_s == (0.0, 0.0, 0.0)
    air = SimPlant(ServeConfig(scenario=airborne_scenario(tmp_path, altitude_m=25.0)))
    assert air.state.pos_ned_m == (0.0, 0.0, -25.0) and not air.state.on_ground
    assert (air.n_steps, air.time_usec) == (2 * RATE_HZ, 0)
