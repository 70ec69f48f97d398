"""Real processes on real loopback sockets for protocol-level tests: SITL, daemon and a GCS client.

Every process is started by the test with ephemeral ports, in lockstep with
``--speed 0`` unless a test asks otherwise, and killed at the end of the test
whatever happens (``Stack.close``). Waits are bounded by generous timeouts
and judged by what arrives, never by wall-clock deadlines.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from pymavlink import mavutil

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = REPO / "config" / "scenarios"
TIMEOUT_S = 30.0
RCVBUF_BYTES = 4 << 20


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + os.pathsep + e.get("PYTHONPATH", "")
    return e


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Proc:
    def __init__(self, name: str, args: list[str], log_path: Path) -> None:
        self.name = name
        self.log_path = log_path
        self._log = log_path.open("wb")
        self.p = subprocess.Popen([sys.executable, *args], cwd=REPO, env=env(), stdout=subprocess.PIPE,
                                  stderr=self._log, stdin=subprocess.DEVNULL)

    def read_line(self, timeout_s: float = TIMEOUT_S) -> str:
        assert self.p.stdout is not None
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            line = self.p.stdout.readline()
            if line:
                return line.decode().strip()
            if self.p.poll() is not None:
                break
        raise AssertionError(f"{self.name} printed nothing; log:\n{self.stderr()}")

    def stderr(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")[-4000:]

    def stop(self, sig_timeout_s: float = 10.0) -> int:
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(sig_timeout_s)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self._log.close()
        if self.p.stdout is not None:
            self.p.stdout.close()
        return self.p.returncode

    def wait(self, timeout_s: float = TIMEOUT_S) -> int:
        return self.p.wait(timeout_s)


def read_tlog(path: Path) -> list[Any]:
    """Every message in a tlog, each with its ``_timestamp`` (wall seconds when logged)."""
    conn = mavutil.mavlink_connection(str(path))
    try:
        out = []
        while (m := conn.recv_match()) is not None:
            out.append(m)
        return out
    finally:
        conn.close()


def start_sitl(tmp: Path, scenario: Path | None = None, seed: int = 1, speed: float = 0.0,
               extra: list[str] | None = None, name: str = "sitl") -> tuple[Proc, int]:
    args = ["-m", "sitl", "serve", "--port", "0", "--speed", str(speed), "--seed", str(seed),
            "--truth-log", str(tmp / f"{name}_truth.csv")]
    if scenario is not None:
        args += ["--scenario", str(scenario)]
    proc = Proc(name, args + (extra or []), tmp / f"{name}.log")
    line = proc.read_line()
    assert line.startswith("SITL listening on"), line
    return proc, int(line.rsplit(":", 1)[1])


def start_daemon(tmp: Path, sim_port: int, gcs_port: int, api_port: int,
                 extra: list[str] | None = None, name: str = "daemon") -> Proc:
    log_dir = tmp / f"{name}_logs"
    args = ["-m", "autopilot", "--sim-port", str(sim_port), "--gcs-port", str(gcs_port),
            "--api-port", str(api_port), "--log-dir", str(log_dir)]
    return Proc(name, args + (extra or []), tmp / f"{name}.log")


class Gcs:
    """The test as a ground station: pymavlink on the port the daemon sends GCS traffic to."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=190, dialect="common")
        # A test busy elsewhere (a barrage thread holding the GIL) reads late; the kernel's default ~200 KB
        # then fills and drops what comes next, a COMMAND_ACK among it. Ask for more (capped by rmem_max).
        self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF_BYTES)
        self.statustexts: list[str] = []

    def recv(self, types: str | list[str] | None = None, timeout_s: float = TIMEOUT_S,
             cond: Callable[[Any], bool] | None = None) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = self.conn.recv_match(blocking=True, timeout=0.2)
            if m is None:
                continue
            if m.get_type() == "STATUSTEXT":
                self.statustexts.append(m.text)
            if types is not None:
                wanted = [types] if isinstance(types, str) else types
                if m.get_type() not in wanted:
                    continue
            if cond is None or cond(m):
                return m
        raise AssertionError(f"no {types} within {timeout_s} s (statustexts: {self.statustexts[-5:]})")

    def heartbeat(self) -> None:
        self.conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def wait_vehicle(self, ready: bool = True) -> Any:
        """The autopilot's heartbeat; with ``ready``, one that says IMU data flows (not BOOT)."""
        hb = self.recv("HEARTBEAT", cond=lambda m: m.get_srcComponent() == 1 and (
            not ready or m.system_status != mavutil.mavlink.MAV_STATE_BOOT))
        self.heartbeat()
        return hb

    def command(self, command: int, *params: float, target_system: int = 1) -> Any:
        p = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(target_system, 1, command, 0, *p)
        return self.recv("COMMAND_ACK", cond=lambda m: m.command == command)

    def set_mode(self, main: int, sub: int = 0) -> Any:
        return self.command(mavutil.mavlink.MAV_CMD_DO_SET_MODE, 1, main, sub)

    def arm(self, arm: bool = True, force: bool = False) -> Any:
        return self.command(mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0,
                            21196 if force else 0)

    def rates(self, roll: float, pitch: float, yaw: float, thrust: float) -> None:
        self.conn.mav.set_attitude_target_send(0, 1, 1, 128, [1, 0, 0, 0], roll, pitch, yaw, thrust)

    def close(self) -> None:
        self.conn.close()


class Stack:
    """SITL + daemon + test GCS, torn down in one call."""

    def __init__(self, tmp: Path, scenario: Path | None = None, seed: int = 1, speed: float = 0.0,
                 sitl_extra: list[str] | None = None, daemon_extra: list[str] | None = None) -> None:
        self.tmp = tmp
        self.procs: list[Proc] = []
        self.sitl, self.sim_port = start_sitl(tmp, scenario, seed, speed, sitl_extra)
        self.procs.append(self.sitl)
        self.gcs_port = free_udp_port()
        self.api_port = free_udp_port()
        self.gcs = Gcs(self.gcs_port)
        self.daemon = start_daemon(tmp, self.sim_port, self.gcs_port, self.api_port, daemon_extra)
        self.procs.append(self.daemon)
        self.truth_log = tmp / "sitl_truth.csv"
        self.log_dir = tmp / "daemon_logs"

    def close(self) -> dict[str, int]:
        codes = {p.name: p.stop() for p in reversed(self.procs)}
        self.gcs.close()
        return codes


@contextmanager
def stack(tmp: Path, **kw: Any) -> Iterator[Stack]:
    s = Stack(tmp, **kw)
    try:
        yield s
    finally:
        s.close()
