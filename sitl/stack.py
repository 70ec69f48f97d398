"""One launcher for the SITL + daemon (+ ground station) stack: child processes on loopback ports.

``make demo`` (sitl/demo.py), the benchmarks (benchmarks/bench_link.py,
bench_load.py, fuzz.py, lossy.py) and the tests (tests/harness.py and
tests/sitl_helpers.py are thin layers over this module) all start the stack
here, the same way:

- every process is ``python -m ...`` in the checkout (sitl/paths.py REPO),
  with it first on PYTHONPATH; stdout is a pipe, stderr goes to a log file;
- the SITL (``python -m sitl serve --port 0``) announces its ephemeral port
  on its first stdout line, which ``launch_sitl`` reads with a timeout; the
  other ports come from ``free_udp_port``;
- ``Stack`` is SITL + daemon, with the scripted ground station
  (sitl/gcs_client.py ``Gcs``) bound to the daemon's GCS port before the
  daemon starts, or without it, for the ground-station program
  (``python -m autopilot.gcs``, ``run_ground_station``);
- stopping is SIGTERM, then SIGKILL after a grace period, newest process
  first, so nothing is left running whatever happens.

A SITL that does not start, or a line that does not come, raises
``StackError``.
"""

from __future__ import annotations

import os
import re
import select
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sitl.gcs_client import TIMEOUT_S, Gcs
from sitl.paths import REPO

GRACE_S = 10.0  # SIGTERM to SIGKILL
_READY = re.compile(r"SITL listening on [\d.]+:(\d+)")  # the SITL's first stdout line (sitl/server/serve.py)


class StackError(AssertionError):
    """A process did not start or print what it should in time. An AssertionError, so a test that
    starts the stack reads as a failed check."""


def env() -> dict[str, str]:
    """The environment of every child: this one, with the checkout first on PYTHONPATH."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + os.pathsep + e.get("PYTHONPATH", "")
    return e


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Proc:
    """``python ARGS`` in the checkout: stdout a pipe, stderr to ``log_path``; ``p`` is the Popen."""

    def __init__(self, name: str, args: list[str], log_path: Path) -> None:
        self.name = name
        self.log_path = log_path
        self._log = log_path.open("wb")
        self.p = subprocess.Popen([sys.executable, *args], cwd=REPO, env=env(), stdout=subprocess.PIPE,
                                  stderr=self._log, stdin=subprocess.DEVNULL)

    def read_line(self, timeout_s: float = TIMEOUT_S) -> str:
        """The next stdout line, stripped. Read unbuffered, so ``p.stdout`` holds back nothing after it."""
        assert self.p.stdout is not None
        fd = self.p.stdout.fileno()
        deadline = time.monotonic() + timeout_s
        line = b""
        while not line.endswith(b"\n"):
            left = deadline - time.monotonic()
            chunk = os.read(fd, 1) if left > 0.0 and select.select([fd], [], [], left)[0] else b""
            if not chunk:  # timed out, or the process closed its stdout (exited)
                raise StackError(f"{self.name} printed {'nothing' if not line else repr(line)}; "
                                 f"log:\n{self.stderr()}")
            line += chunk
        return line.decode().strip()

    def stderr(self) -> str:
        """The tail of the log."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")[-4000:]

    def wait_log(self, pattern: str, timeout_s: float = TIMEOUT_S) -> re.Match[str]:
        """The first match of ``pattern`` in the whole log, waited for: the process logs in its own time,
        so a line about something another process just saw may not be there yet."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while True:
            if not self._log.closed:
                self._log.flush()
            m = rx.search(self.log_path.read_text(errors="replace"))
            if m is not None:
                return m
            if time.monotonic() >= deadline:
                raise StackError(f"{self.name} never logged {pattern!r} in {timeout_s:g} s; log:\n{self.stderr()}")
            time.sleep(0.05)

    def stop(self, sig_timeout_s: float = GRACE_S) -> int:
        """SIGTERM, then SIGKILL after ``sig_timeout_s``; the exit status."""
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(sig_timeout_s)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        return self._closed()

    def kill(self, timeout_s: float = TIMEOUT_S) -> int:
        """SIGKILL if still running; the exit status."""
        if self.p.poll() is None:
            self.p.kill()
        self.p.wait(timeout_s)
        return self._closed()

    def _closed(self) -> int:
        self._log.close()
        if self.p.stdout is not None:
            self.p.stdout.close()
        return self.p.returncode

    def wait(self, timeout_s: float = TIMEOUT_S) -> int:
        return self.p.wait(timeout_s)


def launch_sitl(args: list[str], log_path: Path, name: str = "sitl",
                timeout_s: float = TIMEOUT_S) -> tuple[Proc, int]:
    """``python -m sitl serve --port 0 ARGS``, once it has said which port it bound: (process, port)."""
    proc = Proc(name, ["-m", "sitl", "serve", "--port", "0", *args], log_path)
    try:
        line = proc.read_line(timeout_s)
        m = _READY.fullmatch(line)
        if m is None:
            raise StackError(f"{name} did not start: {line!r}; log:\n{proc.stderr()}")
    except BaseException:
        proc.stop()
        raise
    return proc, int(m[1])


def start_sitl(tmp: Path, scenario: Path | None = None, seed: int = 1, speed: float = 0.0,
               extra: list[str] | None = None, name: str = "sitl", *, truth_log: Path | None = None,
               log_truth: bool = True, transport: str = "udp") -> tuple[Proc, int]:
    """The SITL, logging to ``tmp/NAME.log`` and its truth to ``truth_log`` (``tmp/NAME_truth.csv`` by
    default; none without ``log_truth``); ``transport`` "tcp" makes it listen on TCP (``serve --tcp``)."""
    args = ["--speed", str(speed), "--seed", str(seed)] + (["--tcp"] if transport == "tcp" else [])
    if log_truth:
        args += ["--truth-log", str(truth_log or tmp / f"{name}_truth.csv")]
    if scenario is not None:
        args += ["--scenario", str(scenario)]
    return launch_sitl(args + (extra or []), tmp / f"{name}.log", name)


def start_daemon(tmp: Path, sim_port: int, gcs_port: int, api_port: int, extra: list[str] | None = None,
                 name: str = "daemon", *, log_dir: Path | None = None, transport: str = "udp") -> Proc:
    """``python -m autopilot`` on these ports, logging to ``tmp/NAME.log``, records in ``log_dir``
    (``tmp/NAME_logs`` by default); ``transport`` "tcp" connects to the SITL over TCP (``--sim tcp:...``)."""
    sim = ["--sim-port", str(sim_port)] if transport == "udp" else ["--sim", f"tcp:127.0.0.1:{sim_port}"]
    args = ["-m", "autopilot", *sim, "--gcs-port", str(gcs_port),
            "--api-port", str(api_port), "--log-dir", str(log_dir or tmp / f"{name}_logs")]
    return Proc(name, args + (extra or []), tmp / f"{name}.log")


def run_ground_station(gcs_port: int, args: list[str], timeout_s: float) -> subprocess.CompletedProcess[bytes]:
    """``python -m autopilot.gcs --port GCS_PORT ARGS`` to its end, output on this process's."""
    return subprocess.run([sys.executable, "-m", "autopilot.gcs", "--port", str(gcs_port), *args], cwd=REPO,
                          env=env(), timeout=timeout_s, check=False)


class Stack:
    """SITL + daemon (+ the scripted ground station ``gcs``), torn down in one call (``close``).

    Logs in ``tmp``: sitl.log, daemon.log, the truth log (``truth_log``, default tmp/sitl_truth.csv) and the
    daemon's records (``log_dir``, default tmp/daemon_logs). ``gcs_client=False`` leaves the GCS port to a
    ground-station program (``run_ground_station``). ``transport`` is the sim link's, "udp" or "tcp"."""

    def __init__(self, tmp: Path, scenario: Path | None = None, seed: int = 1, speed: float = 0.0,
                 sitl_extra: list[str] | None = None, daemon_extra: list[str] | None = None, *,
                 gcs_client: bool = True, truth_log: Path | None = None, log_truth: bool = True,
                 log_dir: Path | None = None, transport: str = "udp") -> None:
        self.tmp = tmp
        self.procs: list[Proc] = []
        self._gcs: Gcs | None = None
        self._truth_log = (truth_log or tmp / "sitl_truth.csv") if log_truth else None
        self.log_dir = log_dir or tmp / "daemon_logs"
        try:
            self.transport = transport
            self.sitl, self.sim_port = start_sitl(tmp, scenario, seed, speed, sitl_extra,
                                                  truth_log=self._truth_log, log_truth=log_truth,
                                                  transport=transport)
            self.procs.append(self.sitl)
            self.gcs_port = free_udp_port()
            self.api_port = free_udp_port()
            if gcs_client:
                self._gcs = Gcs(self.gcs_port)
            self.daemon = start_daemon(tmp, self.sim_port, self.gcs_port, self.api_port, daemon_extra,
                                       log_dir=self.log_dir, transport=transport)
            self.procs.append(self.daemon)
        except BaseException:
            self.close()
            raise

    @property
    def gcs(self) -> Gcs:
        if self._gcs is None:
            raise RuntimeError("this stack was started with gcs_client=False")
        return self._gcs

    @property
    def truth_log(self) -> Path:
        if self._truth_log is None:
            raise RuntimeError("this stack was started with log_truth=False")
        return self._truth_log

    def run_ground_station(self, args: list[str], timeout_s: float) -> subprocess.CompletedProcess[bytes]:
        return run_ground_station(self.gcs_port, args, timeout_s)

    def close(self) -> dict[str, int]:
        """Stop every process, newest first; their exit statuses by name."""
        codes = {p.name: p.stop() for p in reversed(self.procs)}
        if self._gcs is not None:
            self._gcs.close()
        return codes


@contextmanager
def stack(tmp: Path, **kw: Any) -> Iterator[Stack]:
    s = Stack(tmp, **kw)
    try:
        yield s
    finally:
        s.close()
