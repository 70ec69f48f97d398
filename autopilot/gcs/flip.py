"""Flip flows: arm, take off, settle, flip (onboard command or ground-streamed eq 14), hover, land.

Which path a flip takes, or why none does, is autopilot/gcs/flip_plan.py's
(the CLI prints it before flying). A refusal of the vehicle's (a flip it
cannot fly) comes back as its COMMAND_ACK result and STATUSTEXT reason.

Onboard: MAV_CMD_USER_1 (param1 axis, param2 signed turns, param3 w_max,
param4 ramp; 0 = the vehicle's FLIP_* defaults), then the vehicle reports
its phases as STATUSTEXT "FLIP: <PHASE>" and ends with "FLIP: complete,
level" in AUTO.LOITER. Streamed: the paper's w_d(t) from
autopilot.core.flip.FlipTrajectory, sent as OFFBOARD body-rate setpoints at
100 Hz of wall time (so the SITL should run at --speed 1), thrust as the
trajectory's multiple of the weight times MPC_THR_HOVER; then a level
attitude setpoint keeping the heading, then AUTO.LOITER.

While flipping, the rotation is summed from consecutive ATTITUDE_QUATERNION
samples (body-frame increments, each < 180 deg at the 200 Hz asked for) and
the altitude loss is the start altitude minus the lowest LOCAL_POSITION_NED.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.core.flip import ALTITUDE_AFTER_ROTATION_S, FlipSpec, FlipTrajectory
from autopilot.core.frames import Quat, q_conj, q_from_euler, q_mul, tilt_rad
from autopilot.gcs.errors import GcsError
from autopilot.gcs.flip_plan import FlipPath, FlipPlan, FlipRequest, plan_flip
from autopilot.gcs.offboard import PRE_STREAM_S, SetpointStream, enter_offboard
from autopilot.gcs.vehicle import Vehicle, at_altitude
from autopilot.identity.mav_enums import LandedState
from autopilot.identity.px4_modes import FlightMode

M = mavlink
log = logging.getLogger(__name__)
MAV_CMD_FLIP = M.MAV_CMD_USER_1
LEVEL_S = 1.0  # level attitude setpoint after the streamed rotation
HOVER_AFTER_S = 2.0
TELEMETRY_HZ = 200.0  # ATTITUDE_QUATERNION / LOCAL_POSITION_NED while flipping
ROTATION_TOLERANCE_DEG = 45.0  # telemetry estimate vs asked: beyond this the flip failed (exit 1)
ALIAS_WARN_RAD = math.radians(120.0)
STABLE_SAMPLES = 10  # consecutive LOCAL_POSITION_NED samples of steady, level hover before flipping
STABLE_CLIMB_M_S = 0.2
STABLE_TILT_RAD = math.radians(3.0)


@dataclass(frozen=True)
class FlipResult:
    rotation_deg: float  # about the flip axis, from attitude telemetry
    altitude_loss_m: float  # altitude at the rotation's start less the lowest until 1 s after it ends
    samples: int  # attitude samples the rotation was summed from


class FlipMonitor:
    """Listener summing body-axis rotation and tracking the lowest altitude while attached.

    Altitude loss is measured as sitl/eval/metrics.py measures it: from the altitude where the rotation
    starts (``FLIP: INCREASE``, eq 14's T1) to the lowest one until 1 s of vehicle time after the rotation
    ends (``FLIP: HOVER``, T4); a streamed flip says when itself (``rotation_started``, ``rotation_ended``).
    """

    def __init__(self, axis: int, start_altitude_m: float) -> None:
        self.axis = axis
        self.start_altitude_m = start_altitude_m
        self.min_altitude_m = start_altitude_m
        self.rotation_rad = 0.0
        self.samples = 0
        self.max_step_rad = 0.0  # largest rotation between two samples: near pi, the sum may have aliased
        self._q: Quat | None = None
        self._altitude_m = start_altitude_m
        self._time_ms = 0  # LOCAL_POSITION_NED's time_boot_ms, last seen
        self._window_end_ms: int | None = None  # set once the rotation has ended
        self._flipping = True  # until told otherwise by the vehicle's STATUSTEXT

    def rotation_started(self) -> None:
        self.start_altitude_m = self.min_altitude_m = self._altitude_m
        self._flipping, self._window_end_ms = True, None

    def rotation_ended(self) -> None:
        self._window_end_ms = self._time_ms + round(1000.0 * ALTITUDE_AFTER_ROTATION_S)

    def __call__(self, m: Any) -> None:
        kind = m.get_type()
        if kind == "STATUSTEXT" and (m.text.startswith("FLIP: start") or m.text.startswith("FLIP: INCREASE")):
            self.rotation_started()  # (an onboard sequence starts on the ground: "start" alone is not enough)
        elif kind == "STATUSTEXT" and m.text.startswith("FLIP: HOVER"):
            self.rotation_ended()
        elif kind == "STATUSTEXT" and m.text.startswith("FLIP: complete"):
            self._flipping = False
        if kind == "LOCAL_POSITION_NED":
            self._altitude_m, self._time_ms = -m.z, int(getattr(m, "time_boot_ms", self._time_ms))
            end = self._window_end_ms
            if (self._flipping and end is None) or (end is not None and self._time_ms <= end):
                self.min_altitude_m = min(self.min_altitude_m, -m.z)
        elif kind == "ATTITUDE_QUATERNION":
            q = (m.q1, m.q2, m.q3, m.q4)
            if self._q is not None:
                dq = q_mul(q_conj(self._q), q)  # body-frame increment
                if dq[0] < 0.0:
                    dq = (-dq[0], -dq[1], -dq[2], -dq[3])
                v = dq[1:]
                s = math.sqrt(sum(x * x for x in v))
                if s > 1e-12:
                    angle = 2.0 * math.atan2(s, dq[0])
                    self.rotation_rad += angle * v[self.axis] / s
                    self.max_step_rad = max(self.max_step_rad, angle)
            self._q = q
            self.samples += 1

    def result(self) -> FlipResult:
        if self.max_step_rad > ALIAS_WARN_RAD:
            log.warning("attitude samples up to %.0f deg apart: the rotation estimate may be off by turns",
                        math.degrees(self.max_step_rad))
        return FlipResult(math.degrees(self.rotation_rad), max(0.0, self.start_altitude_m - self.min_altitude_m),
                          self.samples)


async def wait_stable_hover(v: Vehicle, altitude_m: float) -> None:
    count = 0

    def steady(m: Any) -> bool:
        nonlocal count
        if m.get_type() != "LOCAL_POSITION_NED":
            return False
        att = v.attitude
        ok = (at_altitude(v, altitude_m) and abs(v.climb_rate_m_s) < STABLE_CLIMB_M_S and att is not None
              and tilt_rad(q_from_euler(att.roll_rad, att.pitch_rad, 0.0)) < STABLE_TILT_RAD)
        count = count + 1 if ok else 0
        return count >= STABLE_SAMPLES

    await v.link.wait_for(steady, v.timeout_s, f"a steady level hover at {altitude_m:g} m")


async def _onboard_sequence(v: Vehicle, req: FlipRequest, spec: FlipSpec, from_hover: bool = False) -> None:
    """Arm, take off, flip and land as one onboard sequence that runs on the vehicle's clock.

    The takeoff is sent during the vehicle's spool-up and the flip (param5 = 1: land
    2 s after it) while the takeoff climbs, so the vehicle queues it until it holds its
    altitude. Nothing then waits on this script's wall clock, which makes a lockstep
    run repeatable to the bit for a seed. ``from_hover``: the vehicle already hovers,
    armed: only the flip (and the landing after it).
    """
    mark = v.link.rx_count
    if not from_hover:
        await v.arm()
        await v.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, req.altitude_m,
                        what="takeoff")
    await v.command(MAV_CMD_FLIP, req.axis, req.turns, req.rate_max_rad_s, req.ramp_s, 1.0,
                    what="flip (MAV_CMD_USER_1)")
    climb_s = 0.0 if from_hover else req.altitude_m / 0.5  # generous: the vehicle climbs at MPC_TKO_SPEED >= 0.5
    end = await v.link.wait_for(
        lambda m: m.get_type() == "STATUSTEXT" and m.rx_index > mark
        and (m.text.startswith("FLIP: complete") or m.text.startswith("FLIP: aborted")
             or "flip dropped" in m.text or "flip refused" in m.text),
        v.timeout_s + climb_s + spec.times_s()[5], "FLIP: complete")
    if not end.text.startswith("FLIP: complete"):
        raise GcsError(f"flip failed: {end.text}")
    await v.wait_state(lambda s: s.landed_state == LandedState.ON_GROUND and not s.armed, "landed and disarmed",
                       v.timeout_s + 2.0 + req.altitude_m / 0.2)


async def _streamed(v: Vehicle, spec: FlipSpec, hover: float, monitor: FlipMonitor) -> None:
    traj = FlipTrajectory(spec)
    att = v.attitude
    level = q_from_euler(0.0, 0.0, att.yaw_rad if att is not None else 0.0)

    def flip_setpoint(t_s: float) -> Any:
        s = traj.sample(t_s)
        thrust = s.thrust_mg * hover if math.isfinite(s.thrust_mg) else hover
        return stream.rates(s.rate_d_rad_s, thrust)

    async with SetpointStream(v) as stream:
        stream.use(lambda _t: stream.rates((0.0, 0.0, 0.0), hover))
        await asyncio.sleep(PRE_STREAM_S)
        await enter_offboard(v)
        stream.use(flip_setpoint)  # the ACK means OFFBOARD is flying our setpoints: t = 0 of eq 14
        log.info("streaming eq 14 w_d(t) for %.2f s", traj.duration_s)
        t = spec.times_s()
        await asyncio.sleep(t[1])
        monitor.rotation_started()
        await asyncio.sleep(t[4] - t[1])
        monitor.rotation_ended()
        await asyncio.sleep(traj.duration_s - t[4])
        stream.use(lambda _t: stream.attitude(level, hover))
        await asyncio.sleep(LEVEL_S)
        await v.set_mode("AUTO.LOITER", FlightMode.LOITER)


async def _land_if_armed(v: Vehicle) -> None:
    """A failed flow leaves the vehicle landing, not hovering unattended."""
    if v.armed:
        with contextlib.suppress(GcsError):
            log.warning("asking the vehicle to land")
            v.timeout_s = min(v.timeout_s, 2.0)
            await v.command(M.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, math.nan, math.nan, math.nan, what="land")


async def _fly_onboard(v: Vehicle, req: FlipRequest, spec: FlipSpec, plan: FlipPlan) -> FlipResult:
    from_hover = plan.path is FlipPath.ONBOARD_FROM_HOVER
    for msg_id in (M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED):
        await v.set_message_rate(msg_id, TELEMETRY_HZ)
    if from_hover:
        await wait_stable_hover(v, plan.altitude_m)
    monitor = FlipMonitor(req.axis, plan.altitude_m)
    remove = v.link.add_listener(monitor)
    log.info("flipping: %+g turn(s) about %s, %s", req.turns, ("roll", "pitch")[req.axis], plan.path.value)
    try:
        await _onboard_sequence(v, req, spec, from_hover)
    except (GcsError, asyncio.CancelledError):
        await _land_if_armed(v)
        raise
    finally:
        remove()
    result = monitor.result()
    if abs(result.rotation_deg - req.turns * 360.0) > ROTATION_TOLERANCE_DEG:
        raise GcsError(f"flip rotated {result.rotation_deg:+.0f} deg of the {req.turns * 360.0:+.0f} deg asked "
                       f"(altitude loss {result.altitude_loss_m:.2f} m); the vehicle has landed")
    return result


async def fly_flip(v: Vehicle, req: FlipRequest, plan: FlipPlan | None = None) -> FlipResult:
    """The whole flow by ``plan`` (``plan_flip``'s, made now if not given); returns once landed and disarmed.
    A failure in the air asks the vehicle to land."""
    plan = plan or await plan_flip(v, req)
    spec = plan.spec
    if plan.path is not FlipPath.STREAMED:
        return await _fly_onboard(v, req, spec, plan)
    hover = plan.hover_thrust
    if not v.armed:
        await v.arm()
    try:
        await v.takeoff(req.altitude_m)
        await wait_stable_hover(v, req.altitude_m)
        for msg_id in (M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED):
            await v.set_message_rate(msg_id, TELEMETRY_HZ)
        monitor = FlipMonitor(req.axis, v.altitude_m)
        remove = v.link.add_listener(monitor)
        log.info("flipping: %+g turn(s) about %s, %s", req.turns, ("roll", "pitch")[req.axis], plan.path.value)
        try:
            await _streamed(v, spec, hover, monitor)
        finally:
            remove()
        for msg_id in (M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED):
            await v.set_message_rate(msg_id, 0)
        await v.wait_state(lambda s: s.mode == FlightMode.LOITER, "AUTO.LOITER after the flip")
        await asyncio.sleep(HOVER_AFTER_S)
        await v.land()
    except (GcsError, asyncio.CancelledError):
        await _land_if_armed(v)
        raise
    result = monitor.result()
    if abs(result.rotation_deg - req.turns * 360.0) > ROTATION_TOLERANCE_DEG:
        raise GcsError(f"flip rotated {result.rotation_deg:+.0f} deg of the {req.turns * 360.0:+.0f} deg asked "
                       f"(altitude loss {result.altitude_loss_m:.2f} m); the vehicle has landed")
    return result
