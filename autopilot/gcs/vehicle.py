"""The vehicle as the ground station sees it: its latest state, commands that wait for their effect, parameters.

Every command waits for its COMMAND_ACK (resent once a second, as MAVSDK
does, until the step's timeout) and then for the telemetry that shows the
effect (heartbeat mode or armed bit, landed state, altitude), so a caller
that returns has seen the vehicle do it. A refusal raises ``Refused`` with
the MAV_RESULT name and the daemon's STATUSTEXT reason.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs import params
from autopilot.gcs.connection import MavEndpoint
from autopilot.gcs.errors import Refused, WaitTimeout
from autopilot.identity.mav_enums import FORCE_MAGIC, LandedState
from autopilot.identity.px4_modes import FlightMode, MainMode, mode_from_custom

M = mavlink
log = logging.getLogger(__name__)
COMMAND_RESEND_S = 1.0
ALTITUDE_TOLERANCE_M = 0.3


def set_mode_params(name: str, mode: FlightMode) -> tuple[float, float, float]:
    """DO_SET_MODE params 1..3 for a PX4 mode name (POSCTL is sent as POSCTL; the daemon flies it as ALTCTL)."""
    main, sub = mode.value
    if name.strip().upper() == "POSCTL":
        main, sub = MainMode.POSCTL, 0
    return float(M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(main), float(sub)


def enum_name(enum: str, value: int) -> str:
    entry = M.enums[enum].get(value)
    return entry.name if entry is not None else f"{enum} {value}"


@dataclass(frozen=True, slots=True)
class Attitude:
    roll_rad: float
    pitch_rad: float
    yaw_rad: float


class Vehicle:
    def __init__(self, link: MavEndpoint, timeout_s: float) -> None:
        self.link = link
        self.timeout_s = timeout_s
        self.target = (link.target_system, 1)

    # -- latest state -------------------------------------------------------------------------------
    def _latest(self, kind: str) -> Any:
        return self.link.latest.get(kind)

    @property
    def mode(self) -> FlightMode | None:
        hb = self._latest("HEARTBEAT")
        return mode_from_custom(hb.custom_mode) if hb is not None else None

    @property
    def mode_name(self) -> str:
        hb = self._latest("HEARTBEAT")
        if hb is None:
            return "?"
        mode = mode_from_custom(hb.custom_mode)
        return mode.px4_name if mode is not None else f"custom_mode {hb.custom_mode:#x}"

    @property
    def armed(self) -> bool:
        hb = self._latest("HEARTBEAT")
        return hb is not None and bool(hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def landed_state(self) -> int:
        ess = self._latest("EXTENDED_SYS_STATE")
        return ess.landed_state if ess is not None else LandedState.UNDEFINED

    @property
    def altitude_m(self) -> float:
        """Height above home from LOCAL_POSITION_NED (NED z: up is negative); NaN before any."""
        lp = self._latest("LOCAL_POSITION_NED")
        return -lp.z if lp is not None else math.nan

    @property
    def climb_rate_m_s(self) -> float:
        lp = self._latest("LOCAL_POSITION_NED")
        return -lp.vz if lp is not None else math.nan

    @property
    def attitude(self) -> Attitude | None:
        a = self._latest("ATTITUDE")
        return Attitude(a.roll, a.pitch, a.yaw) if a is not None else None

    async def wait_state(self, cond: Callable[[Vehicle], bool], what: str, timeout_s: float | None = None) -> None:
        """Until ``cond(self)`` holds on the latest state (checked now and after every message)."""
        if cond(self):
            return
        await self.link.wait_for(lambda _m: cond(self), self.timeout_s if timeout_s is None else timeout_s, what)

    # -- commands -----------------------------------------------------------------------------------
    async def command(self, command: int, *params_: float, what: str = "") -> None:
        """COMMAND_LONG until acknowledged; Refused unless ACCEPTED."""
        p = [float(x) for x in params_] + [0.0] * (7 - len(params_))
        label = what or enum_name("MAV_CMD", command)
        loop_left = self.timeout_s
        confirmation = 0
        while True:
            self.link.send(M.MAVLink_command_long_message(*self.target, command, confirmation, *p))
            try:
                ack = await self.link.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == command,
                                               min(COMMAND_RESEND_S, loop_left), f"COMMAND_ACK of {label}")
                break
            except WaitTimeout:
                loop_left -= COMMAND_RESEND_S
                confirmation = min(confirmation + 1, 255)
                if loop_left <= 0.0:
                    raise
                log.debug("no ACK for %s yet, resending", label)
        if ack.result != M.MAV_RESULT_ACCEPTED:
            reason = await self.link.warning_after(ack.rx_index)
            result = enum_name("MAV_RESULT", ack.result)
            raise Refused(f"{label} refused: {result}" + (f": {reason}" if reason else ""))

    @property
    def ready(self) -> bool:
        """The heartbeat says STANDBY or later: IMU data flows and the tilt estimate has aligned (not BOOT)."""
        hb = self._latest("HEARTBEAT")
        return hb is not None and hb.system_status != M.MAV_STATE_BOOT

    async def arm(self, force: bool = False) -> None:
        if not force:  # as MAVSDK's health.is_armable: a vehicle still booting would refuse
            await self.wait_state(lambda v: v.ready, "the heartbeat to show the vehicle ready (not BOOT)")
        await self.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, FORCE_MAGIC if force else 0, what="arm")
        await self.wait_state(lambda v: v.armed, "the heartbeat to show armed")

    async def disarm(self, force: bool = False) -> None:
        await self.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE_MAGIC if force else 0, what="disarm")
        await self.wait_state(lambda v: not v.armed, "the heartbeat to show disarmed")

    async def set_mode(self, name: str, mode: FlightMode) -> None:
        await self.command(M.MAV_CMD_DO_SET_MODE, *set_mode_params(name, mode), what=f"mode {name}")
        await self.wait_state(lambda v: v.mode == mode, f"the heartbeat to show {mode.px4_name}")

    async def takeoff(self, altitude_m: float) -> None:
        """NAV_TAKEOFF to ``altitude_m`` above home; returns in LOITER within 0.3 m of it."""
        if not self.armed:
            raise Refused("takeoff: the vehicle is not armed (arm it first)")
        speed = await params.get_value(self.link, "MPC_TKO_SPEED", self.timeout_s)
        await self.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, altitude_m, what="takeoff")
        expected_s = abs(altitude_m - self.altitude_m) / speed if math.isfinite(self.altitude_m) else 0.0
        await self.wait_state(lambda v: at_altitude(v, altitude_m), f"LOITER at {altitude_m:g} m",
                              self.timeout_s + expected_s)

    async def land(self) -> None:
        """NAV_LAND; returns once the vehicle reports on the ground and disarmed."""
        speed = await params.get_value(self.link, "MPC_LAND_SPEED", self.timeout_s)
        await self.command(M.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, math.nan, math.nan, math.nan, what="land")
        alt = self.altitude_m if math.isfinite(self.altitude_m) else 0.0
        await self.wait_state(lambda v: v.landed_state == LandedState.ON_GROUND and not v.armed,
                              "landed and disarmed", self.timeout_s + max(0.0, alt) / speed)

    async def request_message(self, msg_id: int) -> None:
        await self.command(M.MAV_CMD_REQUEST_MESSAGE, msg_id, what=f"request message {msg_id}")

    async def set_message_rate(self, msg_id: int, rate_hz: float) -> None:
        """SET_MESSAGE_INTERVAL: rate_hz > 0, or 0 for the vehicle's default."""
        interval_us = 1e6 / rate_hz if rate_hz > 0 else 0.0
        await self.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us, what=f"interval of message {msg_id}")


def at_altitude(v: Vehicle, altitude_m: float) -> bool:
    """Airborne in LOITER within ALTITUDE_TOLERANCE_M of ``altitude_m``."""
    return (v.mode == FlightMode.LOITER and v.landed_state == LandedState.IN_AIR
            and abs(v.altitude_m - altitude_m) <= ALTITUDE_TOLERANCE_M)
