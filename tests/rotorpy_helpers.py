"""RotorPy's PX4 bridge and the daemon as two real processes on TCP, and RotorPy's truth to judge them by.

``rotorpy_run`` starts ``tests/rotorpy_plant.py`` (the TCP server, as PX4's simulators are) on a free port,
then the daemon with ``--sim tcp:127.0.0.1:PORT`` and ``config/vehicle_px4_sih.yaml``, and a ground station
on UDP. Both run in lockstep: the plant advances one 4 ms step per answer, so a run's course does not
depend on the machine's load. Waits on the vehicle are in the plant's simulated time (``wait_sim``, read
from its truth file), bounded by a generous wall-clock timeout only so a hung process fails the test.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness import REPO, TIMEOUT_S, Gcs, Proc, free_tcp_port, free_udp_port, mavutil, start_daemon

VEHICLE = REPO / "config" / "vehicle_px4_sih.yaml"
PLANT = REPO / "tests" / "rotorpy_plant.py"
WALL_PER_SIM = 4.0  # wall seconds allowed per simulated second before a wait counts as hung (~1.6 seen)


@dataclass(frozen=True)
class Row:
    """One plant step: RotorPy's state after it (ENU, FLU body, quaternion x y z w) and the daemon's answer."""

    t: float
    x: tuple[float, float, float]
    v: tuple[float, float, float]
    q: tuple[float, float, float, float]
    w: tuple[float, float, float]
    armed: bool
    u: tuple[float, float, float, float]
    missed: int  # steps the plant flew on zero motors so far for want of an answer

    @property
    def z(self) -> float:
        return self.x[2]


def read_truth(path: Path) -> list[Row]:
    rows = []
    for line in path.read_text().splitlines():
        try:
            r = json.loads(line)
        except json.JSONDecodeError:  # the last line, half written
            break
        rows.append(Row(r["t"], tuple(r["x"]), tuple(r["v"]), tuple(r["q"]), tuple(r["w"]), r["armed"],
                        tuple(r["u"]), r["missed"]))
    return rows


class RotorPyRun:
    def __init__(self, tmp: Path, plant: Proc, daemon: Proc, gcs: Gcs, truth: Path) -> None:
        self.tmp, self.plant, self.daemon, self.gcs, self.truth_path = tmp, plant, daemon, gcs, truth
        # MANUAL_CONTROL x (pitch), y (roll), z (throttle 0..1000), r (yaw), sent on every wait's poll once
        # set (the daemon's stick-loss timer counts wall time); None: no sticks.
        self.sticks: tuple[int, int, int, int] | None = None

    def _poll(self, **kw: Any) -> Any:
        if self.sticks is not None:
            self.gcs.conn.mav.manual_control_send(1, *self.sticks, 0)
        m = self.gcs.conn.recv_match(blocking=True, timeout=0.05, **kw)
        if m is not None and m.get_type() == "STATUSTEXT":
            self.gcs.statustexts.append(m.text)
        return m

    def sim_time(self) -> float:
        """The plant's simulated time now (its last truth line)."""
        with self.truth_path.open("rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - 4096))
            lines = f.read().splitlines()
        for line in reversed(lines):
            try:
                return float(json.loads(line)["t"])
            except (json.JSONDecodeError, KeyError, UnicodeDecodeError):
                continue
        return 0.0

    def wait_sim(self, t_s: float) -> None:
        """Until the plant's time reaches ``t_s``, reading the ground link meanwhile (its STATUSTEXTs kept)."""
        deadline = time.monotonic() + TIMEOUT_S + WALL_PER_SIM * max(0.0, t_s - self.sim_time())
        while self.sim_time() < t_s:
            assert time.monotonic() < deadline, f"plant stuck at t={self.sim_time():.2f} s; daemon log:\n" \
                                                f"{self.daemon.stderr()}\nplant log:\n{self.plant.stderr()}"
            self._poll()

    def wait_text(self, fragment: str, sim_timeout_s: float, since: int | None = None) -> float:
        """Until a STATUSTEXT containing ``fragment`` arrives (within ``sim_timeout_s`` of plant time), or has
        arrived since the ``since``-th; the plant's time when it was read."""
        seen = len(self.gcs.statustexts) if since is None else since
        t_end = self.sim_time() + sim_timeout_s
        deadline = time.monotonic() + TIMEOUT_S + WALL_PER_SIM * sim_timeout_s
        while True:
            if any(fragment in s for s in self.gcs.statustexts[seen:]):
                return self.sim_time()
            t = self.sim_time()
            assert t < t_end and time.monotonic() < deadline, \
                f"no {fragment!r} by t={t:.2f} s: {self.gcs.statustexts[-8:]}"
            self._poll()

    def set_param(self, name: str, value: float) -> None:
        """PARAM_SET, and its PARAM_VALUE echo with the value taken."""
        self.gcs.conn.mav.param_set_send(1, 1, name.encode(), value, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
        echo = self.gcs.recv("PARAM_VALUE", cond=lambda m: m.param_id == name)
        assert abs(echo.param_value - value) < 1e-6, f"{name}: {echo.param_value} not {value}"

    def truth(self) -> list[Row]:
        return read_truth(self.truth_path)


@contextmanager
def rotorpy_run(tmp: Path, *, gps: bool, z0_m: float = 0.0, duration_s: float = 90.0,
                seed: int = 1) -> Iterator[RotorPyRun]:
    """The plant (with HIL_GPS if ``gps``; the plain bridge otherwise), the daemon and a ground station that
    has seen the daemon ready to arm. Everything is stopped at the end, whatever happens."""
    port, gcs_port, api_port = free_tcp_port(), free_udp_port(), free_udp_port()
    truth = tmp / "rotorpy_truth.jsonl"
    args = [str(PLANT), "--port", str(port), "--truth", str(truth), "--z0", str(z0_m), "--seed", str(seed),
            "--duration", str(duration_s)] + (["--gps"] if gps else [])
    plant = Proc("rotorpy", args, tmp / "rotorpy.log")
    procs = [plant]
    gcs: Gcs | None = None
    try:
        daemon = start_daemon(tmp, port, gcs_port, api_port, ["--vehicle", str(VEHICLE)], transport="tcp")
        procs.append(daemon)
        gcs = Gcs(gcs_port)
        gcs.wait_vehicle()
        yield RotorPyRun(tmp, plant, daemon, gcs, truth)
    finally:
        if gcs is not None:
            gcs.close()
        for p in reversed(procs):
            p.stop()


def rotation_about_deg(rows: list[Row], axis: int) -> float:
    """The body rotation about ``axis`` (0 roll, 1 pitch, 2 yaw) over ``rows``: the integral of RotorPy's
    body rate (trapezoid over its steps). FLU's x is FRD's x; y and z change sign."""
    sign = 1.0 if axis == 0 else -1.0
    total = 0.0
    for a, b in zip(rows, rows[1:]):
        total += 0.5 * (a.w[axis] + b.w[axis]) * (b.t - a.t)
    return math.degrees(sign * total)


def first(rows: list[Row], cond: Any, start_t: float = 0.0) -> Row | None:
    return next((r for r in rows if r.t >= start_t and cond(r)), None)
