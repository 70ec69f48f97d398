"""What ``gcs flip`` is asked (``FlipRequest``) and which path it takes, from the vehicle's state and parameters,
or why it takes none.

- onboard, disarmed vehicle: arm, take off, flip and land as one onboard
  sequence (autopilot/gcs/flip.py);
- onboard, armed vehicle hovering (AUTO.LOITER, in the air, at or above
  FLIP_MIN_ALT): the onboard flip from that hover, then land;
- onboard, armed vehicle doing anything else (on the ground, climbing, in
  another mode): refused with the reason, nothing sent. (The flow used to
  fly the ground-streamed flip here while logging "onboard": issue 14.)
- ``--stream``: the ground-streamed flip, armed or not, its thrust scaled by
  the vehicle's own MPC_THR_HOVER as its parameters say, never a constant,
  and its rate and ramps the vehicle's FLIP_W_MAX and FLIP_RAMP_T where the
  request leaves them (the daemon sizes those for its airframe:
  autopilot/params/vehicle_defaults.py), as the onboard flip takes them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import Enum

from autopilot.core.flip import DOUBLE_FLIP, FlipSpec
from autopilot.gcs import params
from autopilot.gcs.errors import Refused
from autopilot.gcs.vehicle import Vehicle
from autopilot.identity.mav_enums import LandedState
from autopilot.identity.px4_modes import FlightMode


@dataclass(frozen=True)
class FlipRequest:
    axis: int  # 0 roll, 1 pitch
    turns: float  # signed
    altitude_m: float = 5.0
    rate_max_rad_s: float = 0.0  # 0 = the vehicle's FLIP_W_MAX
    ramp_s: float = 0.0  # 0 = the vehicle's FLIP_RAMP_T
    stream: bool = False

    def spec(self, rate_max_rad_s: float | None = None, ramp_s: float | None = None) -> FlipSpec:
        """The eq 14 trajectory: the double flip's shape (core DOUBLE_FLIP), with the rate and ramp given here
        (the vehicle's) or the paper's for what the request leaves at 0 (ValueError if bad)."""
        d = DOUBLE_FLIP
        ramp = self.ramp_s or ramp_s or d.ramp_up_s
        return dataclasses.replace(d, axis=self.axis, turns=self.turns,
                                   rate_max_rad_s=self.rate_max_rad_s or rate_max_rad_s or d.rate_max_rad_s,
                                   ramp_up_s=ramp, ramp_down_s=ramp)


class FlipPath(Enum):
    ONBOARD_SEQUENCE = "onboard: arm, take off, flip (MAV_CMD_USER_1), land"
    ONBOARD_FROM_HOVER = "onboard from the current hover: flip (MAV_CMD_USER_1), land"
    STREAMED = "streamed from the ground (OFFBOARD body rates)"


@dataclass(frozen=True)
class FlipPlan:
    path: FlipPath
    hover_thrust: float  # the vehicle's MPC_THR_HOVER, what the streamed flip scales its thrust by
    altitude_m: float  # where the flip starts
    spec: FlipSpec  # the flip with the vehicle's FLIP_W_MAX, FLIP_RAMP_T where the request leaves them

    def describe(self) -> str:
        s = self.spec
        extra = (f", hover thrust MPC_THR_HOVER {self.hover_thrust:.3g}, rate {s.rate_max_rad_s:.3g} rad/s, "
                 f"ramps {s.ramp_up_s:.3g} s") if self.path is FlipPath.STREAMED else ""
        return f"{self.path.value}, at {self.altitude_m:.1f} m{extra}"


def _hovering(v: Vehicle) -> bool:
    return v.mode == FlightMode.LOITER and v.landed_state == LandedState.IN_AIR and math.isfinite(v.altitude_m)


async def plan_flip(v: Vehicle, req: FlipRequest) -> FlipPlan:
    """Which path the flip takes (module docstring), from the vehicle's state and parameters; Refused with the
    reason when none fits."""
    await v.wait_state(lambda s: "EXTENDED_SYS_STATE" in s.link.latest, "EXTENDED_SYS_STATE (landed state)")
    min_alt = await params.get_value(v.link, "FLIP_MIN_ALT", v.timeout_s)
    hover = await params.get_value(v.link, "MPC_THR_HOVER", v.timeout_s)
    spec = req.spec()
    if req.stream:
        w = req.rate_max_rad_s or await params.get_value(v.link, "FLIP_W_MAX", v.timeout_s)
        ramp = req.ramp_s or await params.get_value(v.link, "FLIP_RAMP_T", v.timeout_s)
        try:
            spec = req.spec(w, ramp)
        except ValueError as exc:
            raise Refused(f"flip: the vehicle's FLIP_W_MAX {w:g} and FLIP_RAMP_T {ramp:g}: {exc}") from None
        if spec.thrust_elevation * hover > 1.0:
            raise Refused(f"flip: {spec.thrust_elevation:g} x MPC_THR_HOVER {hover:g} exceeds full thrust")
        if req.altitude_m < min_alt:
            raise Refused(f"flip: --alt {req.altitude_m:g} m is below FLIP_MIN_ALT {min_alt:g} m")
        return FlipPlan(FlipPath.STREAMED, hover, req.altitude_m, spec)
    if not v.armed:
        if req.altitude_m < min_alt:
            raise Refused(f"flip: --alt {req.altitude_m:g} m is below FLIP_MIN_ALT {min_alt:g} m")
        return FlipPlan(FlipPath.ONBOARD_SEQUENCE, hover, req.altitude_m, spec)
    if not _hovering(v):
        raise Refused(f"flip: the vehicle is armed but not hovering ({v.mode_name}, "
                      f"{LandedState(v.landed_state).name.lower().replace('_', ' ')}): the onboard flip starts "
                      f"from a hover in AUTO.LOITER; take off first (gcs takeoff), or disarm for the whole "
                      f"sequence, or use --stream")
    if v.altitude_m < min_alt:
        raise Refused(f"flip: the vehicle hovers at {v.altitude_m:.1f} m, below FLIP_MIN_ALT {min_alt:g} m")
    return FlipPlan(FlipPath.ONBOARD_FROM_HOVER, hover, v.altitude_m, spec)
