"""Over-UDP costs: lockstep SITL + daemon throughput and latency, beside the raw UDP and codec floors."""

from __future__ import annotations

import json
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink import codec as mavlink_fast
from benchmarks.bench_core import Row, _pct, time_calls
from sitl.stack import stack

M = mavlink
ECHO = ("import socket,sys\ns=socket.socket(socket.AF_INET,socket.SOCK_DGRAM);s.bind(('127.0.0.1',0))\n"
        "print(s.getsockname()[1],flush=True)\n"
        "while True:\n d,a=s.recvfrom(2048)\n if d==b'q': break\n s.sendto(d,a)\n")


def udp_round_trip(n: int) -> list[float]:
    """Blocking-socket ping-pong with a second process: the floor under any lockstep step."""
    p = subprocess.Popen([sys.executable, "-c", ECHO], stdout=subprocess.PIPE)
    try:
        assert p.stdout is not None
        port = int(p.stdout.readline())
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.settimeout(5.0)
        frame = b"x" * 60
        out = []
        for _ in range(n):
            t0 = time.perf_counter_ns()
            s.sendto(frame, ("127.0.0.1", port))
            s.recvfrom(2048)
            out.append((time.perf_counter_ns() - t0) / 1000.0)
        s.sendto(b"q", ("127.0.0.1", port))
        s.close()
        return out
    finally:
        p.wait(5)
        p.stdout.close() if p.stdout else None


def codec_costs(n: int) -> tuple[list[float], list[float]]:
    mav = M.MAVLink(None, srcSystem=1, srcComponent=51)
    frame = M.MAVLink_hil_sensor_message(123456, 0.1, 0.2, -9.8, 0.01, 0.02, 0.03, 0.2, 0.0, 0.4, 1013.0, 0.0, 10.0,
                                         15.0, 0x1BFF, 0).pack(mav)
    parser = M.MAVLink(None)
    return (time_calls(lambda: parser.parse_buffer(frame), n),
            time_calls(lambda: mavlink_fast.decode_hil_sensor(frame), n))


def _fresh_attitude(gcs: object) -> tuple[object, float]:
    """The newest ATTITUDE (vehicle time) and the wall time it arrived: drain what queued up."""
    while gcs.recv_match(blocking=False) is not None:  # type: ignore[attr-defined]
        pass
    m = gcs.recv_match(type="ATTITUDE", blocking=True, timeout=10)  # type: ignore[attr-defined]
    return m, time.monotonic()


def lockstep_flight(hover_s: float, daemon_extra: list[str] | None = None) -> tuple[float, dict[str, float]]:
    """SITL (lockstep, speed 0) + daemon + a pymavlink GCS: arm, take off, hover; steps/s while flying.
    The daemon's latency.json, and ``ulog_files``: how many ULogs it wrote."""
    tmp = Path(tempfile.mkdtemp(prefix="bench_"))
    with stack(tmp, log_truth=False, daemon_extra=daemon_extra) as s:  # no truth log: its formatting would be
        # part of the figure
        gcs = s.gcs.conn
        while True:
            hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=30)
            if hb is None:
                raise RuntimeError("no vehicle")
            if hb.get_srcComponent() == 1 and hb.system_status != M.MAV_STATE_BOOT:
                break
        gcs.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        gcs.mav.command_long_send(1, 1, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 5.0)
        while True:
            m = gcs.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=30)
            if m is None or m.z < -4.8:
                break
        a, w0 = _fresh_attitude(gcs)
        time.sleep(hover_s)
        b, w1 = _fresh_attitude(gcs)
        steps_per_s = (b.time_boot_ms - a.time_boot_ms) / 1000.0 * 500.0 / (w1 - w0)
    stats = json.loads((s.log_dir / "latency.json").read_text())
    stats["ulog_files"] = len(list(s.log_dir.glob("*.ulg")))
    return steps_per_s, stats


def run(quick: bool = False) -> list[Row]:
    n = 2000 if quick else 10000
    rtt = udp_round_trip(n)
    slow, fast = codec_costs(n)
    rate, lat = lockstep_flight(2.0 if quick else 6.0)
    rtt_med = statistics.median(rtt)
    return [
        Row("UDP round trip, 2 processes (floor)", rtt_med, _pct(rtt, 0.99), "us"),
        Row("pymavlink parse HIL_SENSOR", statistics.median(slow), _pct(slow, 0.99), "us"),
        Row("struct decode HIL_SENSOR (mavlink_fast)", statistics.median(fast), _pct(fast, 0.99), "us"),
        Row("lockstep SITL+daemon over UDP, flying", rate, rate, "steps/s", ">= 4,000 steps/s",
            f"{rate / 500:.1f}x real time; floor {1e6 / rtt_med:.0f}/s (RTT)"),
        Row("daemon IMU-in -> actuator-out latency", lat["median_us"], lat["p99_us"], "us",
            "<= 100 / 400 us", f"x {lat['median_us'] / rtt_med:.2f} RTT"),
    ]
