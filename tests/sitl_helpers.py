"""Shared pieces of the `python -m sitl serve` process tests: a raw-socket controller, the SITL process, its fixture.

The SITL is started by the stack's launcher (sitl/stack.py ``launch_sitl``),
as the demo, the benchmarks and tests/harness.py start it. Every test that
uses the ``sitl`` fixture runs over both sim-link transports (the
``transport`` fixture: UDP, and TCP with the SITL listening, as PX4's
simulators do); a test about datagrams narrows it with
``@pytest.mark.parametrize("transport", ["udp"])``.
"""

from __future__ import annotations

import csv
import re
import socket
import struct
import subprocess
from collections import Counter, deque
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.params.vehicle_file import load_vehicle
from sitl.paths import CONFIG
from sitl.paths import REPO as REPO  # re-exported: the cwd of the tests' subprocesses
from sitl.plant.rotors import hover_command
from sitl.server.truth_log import COLUMNS
from sitl.stack import Proc, env, launch_sitl

ENV = env()
RECV_TIMEOUT_S = 5.0
STARTUP_TIMEOUT_S = 60.0
EXIT_TIMEOUT_S = 60.0
RATE_HZ = 500
STEP_US = 1_000_000 // RATE_HZ
G = 9.81
# The SITL protocol's mechanics are checked to the bit on the idealised vehicle: noise-free, no ESC_STATUS.
# (The SITL's own default, and so the end-to-end flights', is the realistic config/vehicle.yaml.)
VEHICLE_FILE = IDEAL_VEHICLE_FILE = CONFIG / "vehicle_ideal.yaml"
NOISY_VEHICLE_FILE = CONFIG / "vehicle_noisy.yaml"
HOVER = hover_command(load_vehicle(VEHICLE_FILE))
OFF = (0.0, 0.0, 0.0, 0.0)
EXPECTED_FIELDS = 0b1_1011_1111_1111  # accel, gyro, mag xyz; abs pressure; pressure alt; temperature


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def airborne_scenario(tmp_path: Path, altitude_m: float = 10.0, duration_s: float = 2.0) -> Path:
    path = tmp_path / "airborne.yaml"
    path.write_text(f"name: airborne\nduration_s: {duration_s}\nseed: 3\nvehicle: {VEHICLE_FILE}\n"
                    f"controller_config: {CONFIG / 'controller.yaml'}\n"
                    f"start: {{airborne: true, altitude_m: {altitude_m}}}\n")
    return path


TRANSPORTS = ["udp", "tcp"]


@pytest.fixture(params=TRANSPORTS)
def transport(request) -> str:
    """The sim link's transport for the ``sitl`` fixture's SITL and controllers."""
    return request.param


class Controller:
    """The daemon's side of the sim link: a UDP socket (or a TCP connection to the SITL's listener, as PX4
    makes one), pymavlink to parse (one parser for the stream, so frames split across reads are whole)."""

    def __init__(self, port: int, transport: str = "udp") -> None:
        self.tcp = transport == "tcp"
        self.plant = ("127.0.0.1", port)
        if self.tcp:
            self.sock = socket.create_connection(self.plant, timeout=RECV_TIMEOUT_S)
            self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        else:
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(RECV_TIMEOUT_S)
        self.mav = mavlink.MAVLink(None, 1, 1)
        self.parser = mavlink.MAVLink(None)
        self.seen: Counter[str] = Counter()
        self.truth: list[mavlink.MAVLink_message] = []
        self._parsed: deque[mavlink.MAVLink_message] = deque()

    def send(self, data: bytes) -> None:
        if self.tcp:
            self.sock.sendall(data)
        else:
            self.sock.sendto(data, self.plant)

    def heartbeat(self) -> None:
        self.send(bytes(self.mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0,
                                                  mavlink.MAV_STATE_STANDBY).pack(self.mav)))

    def next_sensor(self) -> mavlink.MAVLink_message:
        while True:
            while not self._parsed:
                data = self.sock.recv(65536)
                assert data, "the SITL closed the connection"
                self._parsed.extend(self.parser.parse_buffer(data) or [])
            msg = self._parsed.popleft()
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
    """One ``python -m sitl serve`` process: ``proc`` its Popen, ``port`` the port it announced."""

    def __init__(self, launched: Proc, port: int, transport: str = "udp") -> None:
        self.transport = transport
        self.launched = launched
        self.proc: subprocess.Popen[bytes] = launched.p
        self.port, self.stderr_path = port, launched.log_path
        self.controllers: list[Controller] = []

    def controller(self, heartbeat: bool = True) -> Controller:
        ctl = Controller(self.port, self.transport)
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
def sitl(tmp_path, transport):
    """Start ``python -m sitl serve --port 0 --speed 0 ARGS`` (with ``--tcp`` when the transport is TCP);
    every process is killed at the end."""
    started: list[Sitl] = []

    def start(*args: str) -> Sitl:
        # The protocol's mechanics, checked to the bit: on the idealised vehicle, whose IMU is noise-free and
        # which sends no ESC_STATUS, unless the test names a vehicle (the default is the realistic one).
        vehicle = [] if "--vehicle" in args else ["--vehicle", str(IDEAL_VEHICLE_FILE)]
        tcp = ["--tcp"] if transport == "tcp" else []
        proc, port = launch_sitl(["--speed", "0", *tcp, *vehicle, *args], tmp_path / f"sitl{len(started)}.stderr",
                                 timeout_s=STARTUP_TIMEOUT_S)
        s = Sitl(proc, port, transport)
        started.append(s)
        return s

    yield start
    for s in started:
        for ctl in s.controllers:
            ctl.close()
        s.launched.kill(EXIT_TIMEOUT_S)


def read_log(path: Path) -> list[dict[str, float]]:
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        assert tuple(reader.fieldnames) == COLUMNS
        return [{k: float(v) for k, v in row.items()} for row in reader]
