"""The standard drone tools as the tests run them: MAVSDK-Python, MAVProxy, pymavlink's scripts.

Every tool is the real, unmodified program from the test environment (the
``test`` extra installs them); a missing tool is a failure, never a skip.
Waits are bounded and judged by what the tool reports, not by sleeping.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import harness

BIN = Path(sys.executable).parent  # the venv's scripts: mavproxy.py, mavlogdump.py


def tool(name: str) -> Path:
    """A script the test extra installs next to the interpreter (fails, not skips, when missing)."""
    path = BIN / name
    assert path.is_file(), f"{name} not found in {BIN}: install the project's test extra (pip install -e '.[test]')"
    return path


# -- MAVSDK ---------------------------------------------------------------------------------------
@dataclass
class Drone:
    """A MAVSDK system and its plugins (mavsdk 4.x: the native binding, asyncio API in mavsdk.asyncio)."""

    system: Any
    telemetry: Any
    action: Any
    offboard: Any
    param: Any


@asynccontextmanager
async def mavsdk_drone(api_port: int, timeout_s: float = harness.TIMEOUT_S) -> AsyncIterator[Drone]:
    """MAVSDK as a ground station listening on the daemon's offboard-API port, as a user connects it.

    mavsdk 4.x runs MAVSDK in-process (libcmavsdk.so ships in the wheel): no mavsdk_server, no
    gRPC port, so tests on different API ports run in parallel without any other port."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.offboard import OffboardAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://0.0.0.0:{api_port}")
        system = await mavsdk.first_autopilot(timeout_s=timeout_s)
        assert system is not None, f"MAVSDK found no autopilot on udpin://0.0.0.0:{api_port} in {timeout_s} s"
        drone = Drone(system, TelemetryAsync(system), ActionAsync(system), OffboardAsync(system), ParamAsync(system))
        try:
            yield drone
        finally:
            for plugin in (drone.telemetry, drone.action, drone.offboard, drone.param):
                plugin.destroy()


async def first(stream: AsyncIterator[Any], cond: Callable[[Any], bool], what: str,
                timeout_s: float = harness.TIMEOUT_S) -> Any:
    """The first item of a MAVSDK subscription that satisfies ``cond``, within ``timeout_s``."""
    import asyncio

    async def scan() -> Any:
        async for item in stream:
            if cond(item):
                return item
        raise AssertionError(f"stream ended before {what}")

    try:
        return await asyncio.wait_for(scan(), timeout_s)
    except TimeoutError:
        raise AssertionError(f"MAVSDK never reported {what} within {timeout_s} s") from None
    finally:
        await stream.aclose()  # type: ignore[attr-defined]


# -- MAVProxy -------------------------------------------------------------------------------------
class MavProxy:
    """mavproxy.py driven through its stdin, as a headless user would; its output is the verdict.

    MAVProxy has no batch mode that reads commands: ``--non-interactive`` ignores stdin, and the
    interactive shell works on a pipe and exits (status 1) at end of input.
    """

    def __init__(self, gcs_port: int, state_dir: Path) -> None:
        state_dir.mkdir(parents=True, exist_ok=True)
        args = [sys.executable, str(tool("mavproxy.py")), f"--master=udpin:127.0.0.1:{gcs_port}",
                "--cmd=set param_ftp 0",  # no MAVLink FTP here: the parameter protocol at once, not after a timeout
                f"--state-basedir={state_dir}"]
        self.p = subprocess.Popen(args, cwd=state_dir, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, env={**os.environ, "PYTHONUNBUFFERED": "1"})
        self._out: list[str] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self._mark = 0  # expect() searches output after the end of the previous match

    def _read(self) -> None:
        assert self.p.stdout is not None
        fd = self.p.stdout.fileno()
        while chunk := os.read(fd, 65536):
            with self._lock:
                self._out.append(chunk.decode(errors="replace"))

    @property
    def output(self) -> str:
        with self._lock:
            return "".join(self._out)

    def send(self, line: str) -> None:
        assert self.p.stdin is not None
        self.p.stdin.write((line + "\n").encode())
        self.p.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = harness.TIMEOUT_S) -> re.Match[str]:
        """Wait for ``pattern`` (regex) in the output after the previous match."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = rx.search(self.output, self._mark)
            if m:
                self._mark = m.end()
                return m
            if self.p.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"MAVProxy never printed /{pattern}/ within {timeout_s} s; output:\n"
                             f"{self.output[-3000:]}")

    def command(self, line: str, pattern: str, timeout_s: float = harness.TIMEOUT_S) -> re.Match[str]:
        self.send(line)
        return self.expect(pattern, timeout_s)

    def until(self, line: str, pattern: str, timeout_s: float = harness.TIMEOUT_S,
              every_s: float = 0.5) -> re.Match[str]:
        """Repeat ``line`` until its output matches: for state MAVProxy updates in its own time
        (``param set`` is queued and sent from MAVProxy's idle loop; ``param show`` prints the
        value cached from the vehicle's PARAM_VALUE)."""
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                return self.command(line, pattern, timeout_s=min(every_s, max(0.0, deadline - time.monotonic())))
            except AssertionError:
                if time.monotonic() >= deadline or self.p.poll() is not None:
                    raise

    def close(self, timeout_s: float = 20.0) -> int:
        """End of input: MAVProxy unloads its modules and exits (1 is its status for EOF)."""
        if self.p.stdin is not None and not self.p.stdin.closed:
            self.p.stdin.close()
        try:
            self.p.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()
        self._reader.join(5.0)
        if self.p.stdout is not None:
            self.p.stdout.close()
        return self.p.returncode


# -- stacks ---------------------------------------------------------------------------------------
@dataclass
class SimVehicle:
    """SITL + daemon with no test GCS bound to the daemon's ports: the tool under test owns them."""

    sitl: harness.Proc
    daemon: harness.Proc
    gcs_port: int
    api_port: int
    log_dir: Path
    truth_log: Path

    def close(self) -> dict[str, int]:
        return {p.name: p.stop() for p in (self.daemon, self.sitl)}


def start_vehicle(tmp: Path, speed: float = 1.0, seed: int = 1) -> SimVehicle:
    sitl, sim_port = harness.start_sitl(tmp, speed=speed, seed=seed)
    gcs_port, api_port = harness.free_udp_port(), harness.free_udp_port()
    try:
        daemon = harness.start_daemon(tmp, sim_port, gcs_port, api_port)
    except BaseException:
        sitl.stop()
        raise
    return SimVehicle(sitl, daemon, gcs_port, api_port, tmp / "daemon_logs", tmp / "sitl_truth.csv")
