"""The answer-time budget (``make bench``): IMU-in to actuator-out as the simulator sees it, UDP and TCP, idle
and beside two CPU hogs.

An impatient simulator waits a fixed time for the answer to each HIL_SENSOR:
RotorPy's PX4 bridge 10 ms, after which it applies zero motors (issue 14,
item 8). What it waits is the SITL's round trip, HIL_SENSOR sent to the
HIL_ACTUATOR_CONTROLS that answers it received (``--rtt-csv``): both socket
hops, the daemon's queueing and its control step. Budget: p99.9 under 5 ms
on an otherwise idle machine, half the 10 ms.

One flight per transport and scheduling mode, as deployed: lockstep at
--speed 1 (500 Hz of wall time), arm, take off to 3 m, hover ``window_s``
alone, then ``window_s`` with two busy-loop processes (``HOGS``) competing
for the 2 cores, which is what a loaded laptop or CI runner does to the
loop. The two windows are split by the per-step records' CLOCK_MONOTONIC
stamps (benchmarks/bench_load.py ``Window``), so both see the same process
placement. Each transport flies at normal priority and with daemon and SITL
under SCHED_FIFO (``--rt-priority``, autopilot/realtime.py), the remedy for
hogs: a FIFO task preempts them. The row gives the idle median and p99.9,
the figure beside the hogs next to it, the worst of each, and the 1-minute
load average when the flight started: on a shared VM "idle" means no hogs
of ours, and other users' load is part of the figure.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from benchmarks.bench_core import Row, _pct, format_rows
from benchmarks.bench_load import Window, _fill, hover_at_3m
from sitl.stack import Stack

M = mavlink
HOGS = 2
BUDGET_MS = 5.0  # p99.9, idle: half of RotorPy's 10 ms wait
HOG = "while True:\n    pass\n"


RT_PRIORITY = 50


def flight(tmp: Path, transport: str, window_s: float, rt_priority: int | None = None) -> tuple[Window, Window]:
    """One hovering flight over ``transport``: (idle window, window beside HOGS busy loops)."""
    rtt_csv = tmp / "rtt.csv"
    rt = ["--rt-priority", str(rt_priority)] if rt_priority is not None else []
    s = Stack(tmp, speed=1.0, transport=transport, log_truth=False, daemon_extra=rt,
              sitl_extra=["--rtt-csv", str(rtt_csv), "--stats-json", str(tmp / "sitl.json"), *rt])
    hogs: list[subprocess.Popen[bytes]] = []
    try:
        g = s.gcs
        hover_at_3m(g)
        t0 = time.monotonic()
        time.sleep(window_s)
        idle = Window(t0, time.monotonic())
        hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(HOGS)]
        t1 = time.monotonic()
        time.sleep(window_s)
        loaded = Window(t1, time.monotonic())
        g.heartbeat()
        s.sitl.stop()  # the plant first: the daemon's shutdown "motors off" frame would step it once more
    finally:
        for h in hogs:
            h.kill()
            h.wait()
        s.close()
    _fill([idle, loaded], s.log_dir / "step_timing.csv", rtt_csv)
    return idle, loaded


def _ms(w: Window) -> tuple[float, float, float]:
    """(median, p99.9, worst) of the window's round trips, ms."""
    xs = [x / 1000.0 for x in w.rtt_us]
    if not xs:
        return float("nan"), float("nan"), float("nan")
    return _pct(xs, 0.5), _pct(xs, 0.999), max(xs)


def run(quick: bool = False) -> list[Row]:
    window_s = 3.0 if quick else 10.0
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_answer_") as d:
        for transport in ("udp", "tcp"):
            for rt in (None, RT_PRIORITY):
                tmp = Path(d) / f"{transport}{rt or ''}"
                tmp.mkdir()
                load = os.getloadavg()[0]
                idle, loaded = flight(tmp, transport, window_s, rt)
                med, p999, worst = _ms(idle)
                hmed, hp999, hworst = _ms(loaded)
                verdict = "" if p999 < BUDGET_MS else " MISSED"
                tag = f" [rt {rt}]" if rt else ""
                rows.append(Row(f"answer time {transport.upper()}{tag}, idle: median/p99.9", med, p999, "ms",
                                f"p99.9 < {BUDGET_MS:g} ms{verdict}",
                                f"{HOGS} CPU hogs: {hmed:.2f} / {hp999:.2f} ms; worst {worst:.1f} idle, "
                                f"{hworst:.1f} hogs; {len(idle.rtt_us)}+{len(loaded.rtt_us)} steps; load {load:.1f}"))
    return rows


if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
