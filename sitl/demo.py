"""``make demo``: SITL + daemon + ground-station script fly the paper's double flip over MAVLink/UDP.

Starts ``python -m sitl serve`` (lockstep, --speed 0) and ``python -m autopilot``
on free loopback ports (sitl/stack.py, the launcher the tests and benchmarks
use too), runs ``python -m autopilot.gcs flip --axis pitch --turns 2``, stops
everything (SIGTERM, then SIGKILL after a grace period: no leftover
processes), and reads the truth log and the daemon's ULog (its CSV flight
record where the ULog is off, SDLOG_MODE -1) back into a result table and a
PNG of the paper's figures.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

from sitl.eval.flight_report import FlightSummary, load_csv, load_ulog_record, plot_flight, summarize
from sitl.stack import Stack, StackError

log = logging.getLogger(__name__)


def format_summary(summary: FlightSummary, turns: float) -> list[str]:
    rows = [
        ("rotation achieved", f"{summary.rotation_deg:8.1f}", "deg", f"(commanded {360 * turns:+.0f})"),
        ("final attitude error (tilt)", f"{summary.final_attitude_error_deg:8.2f}", "deg", "(1 s after rotation)"),
        ("peak rate error", f"{summary.peak_rate_error_rad_s:8.3f}", "rad/s", "(during rotation)"),
        ("RMS rate error", f"{summary.rms_rate_error_rad_s:8.3f}", "rad/s", "(during rotation)"),
        ("altitude lost", f"{summary.altitude_lost_m:8.2f}", "m", "(rotation start to lowest point)"),
        ("lowest altitude in the flip", f"{summary.min_altitude_in_flip_m:8.2f}", "m", ""),
    ]
    return [f"{name:<30} {value} {unit:<6} {note}" for name, value, unit, note in rows]


def flight_ulog(log_dir: Path) -> Path | None:
    """The daemon's newest ULog (the highest n of log_<n>_<date>.ulg), if it wrote one."""
    logs = [(int(p.name.split("_")[1]), p) for p in log_dir.glob("log_*_*.ulg") if p.name.split("_")[1].isdigit()]
    return max(logs)[1] if logs else None


def run_demo(out: Path, report: Callable[[str], None], seed: int = 1, turns: float = 2.0,
             axis: str = "pitch") -> int:
    """Fly the demo; ``report`` receives the result table (the CLI prints it)."""
    out.mkdir(parents=True, exist_ok=True)
    truth_path = out / "truth.csv"
    log_dir = out / "logs"
    t0 = time.monotonic()
    try:
        stack = Stack(out, seed=seed, gcs_client=False, truth_log=truth_path, log_dir=log_dir,
                      daemon_extra=["--params", str(out / "params.yaml")])
    except StackError as exc:
        log.error("the stack did not start: %s (see %s)", str(exc).splitlines()[0], out / "sitl.log")
        return 1
    try:
        gcs = stack.run_ground_station(["--timeout", "30", "flip", "--axis", axis, "--turns", str(turns)],
                                       timeout_s=120)
    finally:
        codes = stack.close()
    wall = time.monotonic() - t0
    if gcs.returncode != 0:
        log.error("the ground station reported failure (exit %d); logs in %s", gcs.returncode, out)
        return gcs.returncode
    truth = load_csv(truth_path)
    ulog = flight_ulog(log_dir)
    record = load_ulog_record(ulog) if ulog is not None else load_csv(log_dir / "flight_record.csv")
    summary = summarize(truth, record, axis=0 if axis == "roll" else 1)
    png = plot_flight(truth, record, out / "double_flip.png", f"{turns:+g} {axis} flip over MAVLink (seed {seed})")
    lines = [f"\nDouble flip over MAVLink/UDP: SITL + daemon + ground station, lockstep, {wall:.1f} s wall",
             "-" * 72, *format_summary(summary, turns), "-" * 72,
             f"plot:          {png}", f"truth log:     {truth_path}",
             f"ULog:          {ulog if ulog is not None else 'none (SDLOG_MODE -1)'}",
             f"flight record: {log_dir / 'flight_record.csv'}",
             f"tlogs:         {', '.join(str(p) for p in sorted(log_dir.glob('*.tlog')))}",
             f"process exits: SITL {codes['sitl']}, daemon {codes['daemon']}"]
    report("\n".join(lines))
    return 0
