"""Ten ground stations at once: the control loop's step time and latency, quiet vs loaded (``make bench``).

SITL in lockstep at --speed 1 (500 Hz of wall time, as deployed) + daemon +
the test's pymavlink GCS: arm, take off to 3 m, hover ``quiet_s`` quiet, then
hover ``hover_s`` with ``clients`` extra ground stations (half on the GCS link,
half on the API link), each sending heartbeats at 1 Hz, SET_ATTITUDE_TARGET
at 50 Hz, a PARAM_REQUEST_LIST at the start and every 5 s, and
SET_MESSAGE_INTERVAL requests (ATTITUDE at 50 Hz, ATTITUDE_QUATERNION at
100 Hz), and counting what they hear. Figures: the daemon's step time
(IMU-in to actuator-out inside its callback, latency.json), how long each
IMU sample sat in the daemon's socket before its step began (the kernel's
receive time to the step: the queueing that load adds on the daemon's side,
latency.json) and the SITL's round trip (HIL_SENSOR out to the answer back, queueing included,
--stats-json), medians and p99; missed steps (SITL vs daemon step counts);
clients that got heartbeats and a complete parameter list; and the steps
whose IMU sample found the daemon busy with ground-link work (links.json
steps_behind_ground_work), the scheduling figure the wall clock's p99 cannot
give on a shared VM.

Quiet and loaded are two windows of the same flight, split by the per-step
records (the daemon's step_timing.csv, the SITL's --rtt-csv, both stamped on
CLOCK_MONOTONIC), and ``run`` pools several such flights, alternating
flights at normal priority with flights where the daemon and the SITL run
under SCHED_FIFO (``--rt-priority``, autopilot/realtime.py; rows tagged
``[rt N]``, or ``[rt refused: normal]`` where the OS would not grant it). Comparing two
separate flights compared two process placements and two moments of the
VM: between back-to-back quiet flights the daemon's median step moved
x0.5-2 and the round-trip p99 x0.5-5, more than ten clients move either.
"""

from __future__ import annotations

import asyncio
import json
import re
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from benchmarks.bench_core import Row, format_rows
from sitl.gcs_client import Gcs
from sitl.stack import Stack

M = mavlink
SETPOINT_HZ = 50.0
PARAM_LIST_EVERY_S = 5.0


@dataclass
class ClientStats:
    heartbeats: int = 0
    param_count: int = 0
    params: set[int] = field(default_factory=set)
    acks: int = 0
    received: int = 0

    @property
    def param_list_complete(self) -> bool:
        return self.param_count > 0 and len(self.params) == self.param_count


class LoadClient(asyncio.DatagramProtocol):
    def __init__(self, sysid: int) -> None:
        self.mav = M.MAVLink(None, srcSystem=sysid, srcComponent=190)
        self.parser = M.MAVLink(None)
        self.parser.robust_parsing = True
        self.stats = ClientStats()
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        s = self.stats
        for m in self.parser.parse_buffer(data) or []:
            s.received += 1
            kind = m.get_type()
            if kind == "HEARTBEAT" and m.get_srcComponent() == 1:
                s.heartbeats += 1
            elif kind == "PARAM_VALUE":
                s.param_count = m.param_count
                s.params.add(m.param_index)
            elif kind == "COMMAND_ACK":
                s.acks += 1
        self.parser.buf, self.parser.buf_index = bytearray(), 0

    def send(self, msg: Any, port: int) -> None:
        if self.transport is not None:
            self.transport.sendto(bytes(msg.pack(self.mav)), ("127.0.0.1", port))


async def _client(c: LoadClient, port: int, duration_s: float) -> None:
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    next_hb = next_list = t0
    c.send(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                          M.MAVLINK_MSG_ID_ATTITUDE, 20_000, 0, 0, 0, 0, 0), port)
    c.send(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                          M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 10_000, 0, 0, 0, 0, 0), port)
    k = 0
    while (now := loop.time()) - t0 < duration_s:
        if now >= next_hb:
            next_hb += 1.0
            c.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3), port)
        if now >= next_list:
            next_list += PARAM_LIST_EVERY_S
            c.send(M.MAVLink_param_request_list_message(1, 1), port)
        c.send(M.MAVLink_set_attitude_target_message(int((now - t0) * 1000), 1, 1, 128, [1, 0, 0, 0], 0, 0, 0,
                                                     0.33), port)
        k += 1
        await asyncio.sleep(max(0.0, t0 + k / SETPOINT_HZ - loop.time()))


async def run_clients(ports: dict[str, int], n: int, duration_s: float) -> list[ClientStats]:
    loop = asyncio.get_running_loop()
    clients = []
    for i in range(n):
        _, c = await loop.create_datagram_endpoint(lambda i=i: LoadClient(200 + i), local_addr=("127.0.0.1", 0))
        clients.append(c)
    try:
        async with asyncio.TaskGroup() as tg:
            for i, c in enumerate(clients):
                tg.create_task(_client(c, ports["gcs" if i % 2 == 0 else "api"], duration_s))
        await asyncio.sleep(1.0)  # what is still on its way
    finally:
        for c in clients:
            if c.transport is not None:
                c.transport.close()
    return [c.stats for c in clients]


@dataclass
class Window:
    """A stretch of one flight on CLOCK_MONOTONIC (time.monotonic), and what was recorded in it."""
    t0_s: float
    t1_s: float
    step_us: list[float] = field(default_factory=list)
    wait_us: list[float] = field(default_factory=list)
    behind: int = 0
    rtt_us: list[float] = field(default_factory=list)

    def takes(self, t: float) -> bool:
        return self.t0_s <= t < self.t1_s


@dataclass
class LoadResult:
    clients: list[ClientStats]
    sitl: dict[str, Any]
    daemon: dict[str, Any]
    altitude_end_m: float
    links: dict[str, Any] = field(default_factory=dict)
    quiet: Window | None = None
    loaded: Window | None = None
    realtime: bool = False  # daemon and SITL ran under SCHED_FIFO

    @property
    def steps_missed(self) -> int:
        return max(0, self.sitl["steps"] - self.daemon["steps"])

    @property
    def clients_held(self) -> int:
        return sum(c.heartbeats > 0 and c.param_list_complete for c in self.clients)


def _fill(windows: list[Window], step_csv: Path, rtt_csv: Path) -> None:
    for line in step_csv.read_text().splitlines()[1:]:
        t, step, wait, behind, _ground = line.split(",")
        for w in windows:
            if w.takes(float(t)):
                w.step_us.append(float(step))
                if wait:
                    w.wait_us.append(float(wait))
                w.behind += behind == "1"
    for line in rtt_csv.read_text().splitlines()[1:]:
        t, rtt = line.split(",")
        for w in windows:
            if w.takes(float(t)):
                w.rtt_us.append(float(rtt))


def hover_at_3m(g: Gcs) -> None:
    """Arm, take off to 3 m and wait for the daemon's LOITER (PX4 custom main mode 3 in the top byte)."""
    g.wait_vehicle()
    assert g.arm().result == M.MAV_RESULT_ACCEPTED, g.statustexts
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0).result == M.MAV_RESULT_ACCEPTED
    g.recv("HEARTBEAT", timeout_s=60, cond=lambda m: m.get_srcComponent() == 1 and m.custom_mode >> 24 == 3)


def flight(tmp: Path, clients: int, hover_s: float, quiet_s: float = 0.0, rt_priority: int | None = None) -> LoadResult:
    """One flight: ``quiet_s`` of hover alone, then ``hover_s`` with ``clients`` ground stations (or alone);
    daemon and SITL under SCHED_FIFO at ``rt_priority`` if given (and granted)."""
    rt = ["--rt-priority", str(rt_priority)] if rt_priority is not None else []
    s = Stack(tmp, speed=1.0, daemon_extra=rt,
              sitl_extra=["--stats-json", str(tmp / "sitl.json"), "--rtt-csv", str(tmp / "rtt.csv"), *rt])
    try:
        g = s.gcs
        hover_at_3m(g)
        m = re.search(r"local ports sim \d+ gcs (\d+) api (\d+)", s.daemon.stderr())
        assert m, s.daemon.stderr()
        ports = {"gcs": int(m[1]), "api": int(m[2])}
        t0 = time.monotonic()
        time.sleep(quiet_s)
        quiet = Window(t0, time.monotonic())
        if clients:
            stats = asyncio.run(run_clients(ports, clients, hover_s))
            loaded = Window(quiet.t1_s, quiet.t1_s + hover_s)  # not the second after, when they are gone
        else:
            stats, loaded = [], None
            time.sleep(hover_s + 1.0)
            quiet.t1_s = time.monotonic()
        g.heartbeat()
        alt = -g.recv("LOCAL_POSITION_NED", cond=lambda m: True).z
        s.sitl.stop()  # the plant first: the daemon's shutdown "motors off" frame would step it once more
    finally:
        s.close()
    granted = bool(rt) and all("SCHED_FIFO priority" in p.stderr() and "normal priority" not in p.stderr()
                               for p in (s.sitl, s.daemon))
    windows = [quiet] + ([loaded] if loaded is not None else [])
    _fill(windows, s.log_dir / "step_timing.csv", tmp / "rtt.csv")
    return LoadResult(stats, json.loads((tmp / "sitl.json").read_text()),
                      json.loads((s.log_dir / "latency.json").read_text()), alt,
                      json.loads((s.log_dir / "links.json").read_text()),
                      quiet if quiet_s > 0.0 or not clients else None, loaded, granted)


def _median_p99(xs: list[float]) -> tuple[float, float]:
    v = sorted(xs)
    return (v[len(v) // 2], v[int(len(v) * 0.99)]) if v else (float("nan"), float("nan"))


RT_PRIORITY = 50


def run(quick: bool = False, clients: int = 10) -> list[Row]:
    """Flights at normal priority and with --rt-priority, alternating so both see the same VM."""
    window_s, pairs = (3.0, 1) if quick else (10.0, 3)
    by_mode: dict[bool, list[LoadResult]] = {False: [], True: []}
    with tempfile.TemporaryDirectory(prefix="bench_load_") as d:
        for k in range(pairs):
            for rt in (False, True):
                tmp = Path(d) / f"{k}{'rt' if rt else ''}"
                tmp.mkdir()
                by_mode[rt].append(flight(tmp, clients, window_s, window_s, RT_PRIORITY if rt else None))
    granted = all(r.realtime for r in by_mode[True])
    return (_rows("", by_mode[False], clients)
            + _rows(f"rt {RT_PRIORITY}" if granted else "rt refused: normal", by_mode[True], clients))


def _rows(mode: str, results: list[LoadResult], clients: int) -> list[Row]:
    quiet = [r.quiet for r in results if r.quiet is not None]
    loaded = [r.loaded for r in results if r.loaded is not None]
    tag = f" [{mode}]" if mode else ""
    rows = []
    for what, attr in (("daemon step (IMU-in -> actuator-out)", "step_us"),
                       ("IMU sample wait in the daemon (kernel -> step)", "wait_us"),
                       ("SITL round trip (queueing included)", "rtt_us")):
        q = _median_p99([x for w in quiet for x in getattr(w, attr)])
        lo = _median_p99([x for w in loaded for x in getattr(w, attr)])
        if q[0] != q[0] or lo[0] != lo[0]:
            continue  # no kernel receive timestamps on this OS
        per_flight = [_median_p99(getattr(wl, attr))[1] / _median_p99(getattr(wq, attr))[1]
                      for wq, wl in zip(quiet, loaded)]
        rows.append(Row(f"{what}, quiet{tag}", q[0], q[1], "us"))
        rows.append(Row(f"{what}, {clients} GCS clients{tag}", lo[0], lo[1], "us", "<= 1.2 x quiet",
                        f"x {lo[0] / q[0]:.2f} median, x {lo[1] / q[1]:.2f} p99 (flights x "
                        f"{min(per_flight):.2f}-{max(per_flight):.2f})"))
    n_q, n_l = sum(len(w.step_us) for w in quiet), sum(len(w.step_us) for w in loaded)
    rows.append(Row(f"steps whose sample waited for ground work: quiet / loaded{tag}",
                    sum(w.behind for w in quiet), sum(w.behind for w in loaded), "count", "",
                    f"of {n_q} / {n_l} steps, {len(results)} flights"))
    resends = sum(r.sitl["resends"] for r in results)
    rows.append(Row(f"{clients} GCS clients: held / steps missed{tag}",
                    sum(r.clients_held for r in results) / len(results), sum(r.steps_missed for r in results),
                    "count", f"{clients} / 0",
                    f"altitude {min(r.altitude_end_m for r in results):.2f}-"
                    f"{max(r.altitude_end_m for r in results):.2f} m; resends {resends}"))
    return rows


if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
