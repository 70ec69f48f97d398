"""What the ULog costs the control step: IMU-in to actuator-out with the ULog on and off, in one flight.

The daemon packs a step's ULog topics after its actuator reply is on the wire and writes them once a
second (autopilot/daemon/ulog_recorder.py), so the figure that matters is the step's own latency. Two
separate flights would compare two process placements and two moments of this VM (benchmarks/bench_load.py
saw a quiet flight's median move x0.5-2 between runs, and back-to-back flights here read 97 to 312 us with
the ULog on or off alike), so one lockstep hover is split into windows: SDLOG_MODE is switched between 0
(on) and -1 (off) over the parameter protocol, which ends the ULog file or starts a new one, and the
daemon's per-step records (step_timing.csv, stamped on CLOCK_MONOTONIC) are cut at the switches' echoes,
a settling margin dropped after each. The target (issue 15) is "within 5 %": the median over the on
windows' steps against the off windows'.
"""

from __future__ import annotations

import csv
import statistics
import struct
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from benchmarks.bench_core import Row, _pct
from sitl.stack import stack

M = mavlink
TARGET_RATIO = 1.05
SETTLE_S = 0.3  # after each switch: the file's close or open is not the steady cost


def _set_sdlog_mode(gcs: object, value: int) -> float:
    """PARAM_SET (an int32 sent bytewise, as the daemon declares) and the wall time of its echo."""
    wire = struct.unpack("<f", struct.pack("<i", value))[0]
    gcs.mav.param_set_send(1, 1, b"SDLOG_MODE", wire, M.MAV_PARAM_TYPE_INT32)  # type: ignore[attr-defined]
    while True:
        m = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=10)  # type: ignore[attr-defined]
        if m is None:
            raise RuntimeError("no PARAM_VALUE echo for SDLOG_MODE")
        if m.param_id == "SDLOG_MODE" and struct.unpack("<i", struct.pack("<f", m.param_value))[0] == value:
            return time.monotonic()


def _hover(gcs: object) -> None:
    while True:
        hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=30)  # type: ignore[attr-defined]
        if hb is None:
            raise RuntimeError("no vehicle")
        if hb.get_srcComponent() == 1 and hb.system_status != M.MAV_STATE_BOOT:
            break
    gcs.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)  # type: ignore
    gcs.mav.command_long_send(1, 1, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 5.0)  # type: ignore
    while True:
        m = gcs.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=30)  # type: ignore[attr-defined]
        if m is None or m.z < -4.8:
            return


def run(quick: bool = False) -> list[Row]:
    windows, window_s = (4, 1.5) if quick else (8, 2.5)
    tmp = Path(tempfile.mkdtemp(prefix="bench_ulog_"))
    edges: list[tuple[float, bool]] = []  # (window start, ULog on)
    with stack(tmp, log_truth=False) as s:
        gcs = s.gcs.conn
        _hover(gcs)
        edges.append((time.monotonic(), True))
        for k in range(1, windows):
            time.sleep(window_s)
            on = k % 2 == 0  # the first window is on (the default), then off, on, ...
            edges.append((_set_sdlog_mode(gcs, 0 if on else -1), on))
        time.sleep(window_s)
        end = time.monotonic()
    files = len(list(s.log_dir.glob("*.ulg")))
    if files != (windows + 1) // 2:  # one file per window with the ULog on
        raise RuntimeError(f"{files} ULog files for {windows} switches")
    with (s.log_dir / "step_timing.csv").open() as fh:
        rows = [(float(r["mono_s"]), float(r["step_us"])) for r in csv.DictReader(fh)]
    steps: dict[bool, list[float]] = {True: [], False: []}
    per_window: list[str] = []
    bounds = [*edges, (end, True)]
    for (t0, on), (t1, _) in zip(bounds, bounds[1:]):
        window = [us for t, us in rows if t0 + SETTLE_S <= t < t1]
        steps[on] += window
        per_window.append(f"{'on' if on else 'off'} {statistics.median(window):.0f}")
    med_on, med_off = statistics.median(steps[True]), statistics.median(steps[False])
    ratio = med_on / med_off
    verdict = "met" if ratio <= TARGET_RATIO else "MISSED"
    return [
        Row("daemon IMU-in -> actuator-out, ULog on", med_on, _pct(steps[True], 0.99), "us", "<= 1.05 x off",
            f"x {ratio:.3f} of off ({verdict}); one flight, {windows} windows, {len(steps[True])} steps"),
        Row("daemon IMU-in -> actuator-out, ULog off", med_off, _pct(steps[False], 0.99), "us", "",
            f"{len(steps[False])} steps; window medians (us): {', '.join(per_window)}"),
    ]
