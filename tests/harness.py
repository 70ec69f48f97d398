"""Real processes on real loopback sockets for protocol-level tests: SITL, daemon and a GCS client.

A thin layer over the stack's launcher (sitl/stack.py, which the demo and
the benchmarks use too): every process is started by the test with
ephemeral ports, in lockstep with ``--speed 0`` unless a test asks
otherwise, and killed at the end of the test whatever happens
(``Stack.close``). Waits are bounded by generous timeouts and judged by what
arrives, never by wall-clock deadlines.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pymavlink import mavutil

from sitl.gcs_client import RCVBUF_BYTES, TIMEOUT_S, Gcs
from sitl.paths import REPO, SCENARIOS
from sitl.stack import Proc, Stack, env, free_tcp_port, free_udp_port, stack, start_daemon, start_sitl

__all__ = ["REPO", "SCENARIOS", "TIMEOUT_S", "RCVBUF_BYTES", "mavutil", "env", "free_udp_port", "free_tcp_port",
           "Proc", "read_tlog", "start_sitl", "start_daemon", "Gcs", "Stack", "stack"]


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
