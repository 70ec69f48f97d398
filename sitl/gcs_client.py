"""A scripted ground station for the stack (sitl/stack.py): pymavlink on the port the daemon sends GCS traffic to.

What the tests and benchmarks use to talk to the daemon as a ground station
would: heartbeats, COMMAND_LONG with its COMMAND_ACK, modes, arming, rate
setpoints, and waits judged by what arrives (STATUSTEXTs are collected on
the way). A wait that ends without what it waited for raises ``GcsTimeout``.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Callable
from typing import Any

from pymavlink import mavutil

TIMEOUT_S = 30.0
RCVBUF_BYTES = 4 << 20


class GcsTimeout(AssertionError):
    """Nothing that was waited for arrived in time. An AssertionError, so a test that waits reads as a
    failed check, and a caller probing for silence (``except AssertionError``) keeps working."""


class Gcs:
    """The ground station: pymavlink ``udpin`` on ``port``, system 255, component 190 (a GCS's ids)."""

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
        raise GcsTimeout(f"no {types} within {timeout_s} s (statustexts: {self.statustexts[-5:]})")

    def heartbeat(self) -> None:
        self.conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def wait_vehicle(self, ready: bool = True) -> Any:
        """The autopilot's heartbeat; with ``ready``, one that says IMU data flows and the tilt estimate has
        aligned on it (not BOOT: ready to arm)."""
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
