"""Land detection as PX4's multicopter land detector does it: ground contact, then maybe landed, then landed.

Owns the three stages and their hysteresis; the commander owns the landed flag and what a change does
(the "Landed" event, disarming in AUTO.LAND). Read from PX4's
``src/modules/land_detector/MulticopterLandDetector.cpp`` (LNDMC_TRIG_TIME 1 s, a third per stage):

- ground contact: low thrust (at most 30 % of the way from the least thrust to hover), in a climb-rate mode
  a descent asked for, and no vertical movement (below), for 1/3 s;
- maybe landed: ground contact, thrust at its least (10 % of that way; in the manual modes the stick's
  least), not in free fall (|specific force| < 2 m/s^2 for 0.3 s) and not rotating (roll/pitch rate under
  LNDMC_ROT_MAX 20 deg/s, widened 2.5x once maybe landed), for 1/3 s (PX4 falls back to 8 s of this
  without a vertical speed; the accelerometer check below makes that unneeded);
- landed: maybe landed for 1/3 s more.

Any stage whose conditions fail drops at once (PX4's hysteresis delays only false -> true), so a vehicle
that spins up leaves "landed" in the step its thrust rises.

"No vertical movement" is the accelerometer's, never the estimated vertical speed: the estimate is only as
good as its height source, and without one (RotorPy's bridge has no barometer) it ran to -20 m on the
ground and read "still" at 96 m in the air; RotorPy's ground also stops the vehicle without the
accelerometer feeling the impact, so after a drop the estimate keeps falling for seconds. Resting on the
ground the specific force is gravity whatever the thrust (the ground carries the rest), while a vehicle in
the air on low thrust feels only that thrust: low thrust and |f| within 1 m/s^2 of g can only be a vehicle
held up by the ground, so this is PX4's TODO ("we need an accelerometer based check for vertical movement
for flying without GPS") taken in place of PX4's LNDMC_Z_VEL_MAX check, with or without a height source.

Disarmed, the vehicle counts as landed once the accelerometer says it rests (PX4: disarmed is landed), not
while it falls. Thrusts are collective forces, in N, against the weight.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from autopilot.identity.mav_enums import LandedState
from autopilot.identity.px4_modes import FlightMode

TRIGGER_S = 1.0 / 3.0  # LNDMC_TRIG_TIME 1 s over the three stages
FREEFALL_ACCEL_M_S2 = 2.0  # PX4 _get_freefall_state
FREEFALL_TRIGGER_S = 0.3  # PX4 FREEFALL_TRIGGER_TIME_US
ROT_MAX_RAD_S = math.radians(20.0)  # LNDMC_ROT_MAX
WIDEN = 2.5  # PX4's widening of the rotation threshold once maybe landed
LOW_THRUST_FRAC = 0.3  # ground contact: of the way from the least thrust to hover
MIN_THRUST_FRAC = 0.1  # maybe landed, climb-rate modes
MANUAL_MIN_THRUST_MG = 0.1  # maybe landed, manual modes (PX4: MPC_MANTHR_MIN + 0.01 of throttle)
# Resting on the ground |f| = g; this far below g the vehicle accelerates down (the vertical movement
# check of the accelerometer), above it something pushes it (a hand, a bump).
REST_ACCEL_TOL_M_S2 = 1.0
ACCEL_FILTER_S = 0.05  # low-pass of the specific force: rotor vibration (6 m/s^2 per rotor) averages out
DESCENT_VZ_M_S = 0.3  # PX4 DESCENT_TRAJECTORY_VZ_THRESHOLD: a climb-rate setpoint down faster than this
CLIMB_RATE_MODES = (FlightMode.LOITER, FlightMode.ALTCTL, FlightMode.TAKEOFF, FlightMode.LAND)


class Landing(enum.Enum):
    NO_CHANGE = 0
    LIFTOFF = 1  # was landed, now in the air
    AT_REST = 2  # disarmed and resting: landed, nothing to report
    TOUCHDOWN = 3  # armed and settled on the ground: landed, report it


@dataclass
class Hysteresis:
    """True only after the condition has held for ``on_s``; false at once (PX4's systemlib::Hysteresis as
    the land detector sets it)."""

    on_s: float
    state: bool = False
    held_s: float = 0.0

    def update(self, cond: bool, dt: float) -> bool:
        if not cond:
            self.held_s, self.state = 0.0, False
        elif not self.state:
            self.held_s += dt
            self.state = self.held_s >= self.on_s - 1e-9
        return self.state


@dataclass
class LandDetector:
    ground_contact: Hysteresis = field(default_factory=lambda: Hysteresis(TRIGGER_S))
    maybe_landed: Hysteresis = field(default_factory=lambda: Hysteresis(TRIGGER_S))
    landed: Hysteresis = field(default_factory=lambda: Hysteresis(TRIGGER_S))
    freefall: Hysteresis = field(default_factory=lambda: Hysteresis(FREEFALL_TRIGGER_S))
    accel_m_s2: tuple[float, float, float] | None = None  # low-passed specific force, body

    def reset(self, landed: bool) -> None:
        """All three stages set to ``landed`` (PX4: disarmed, every stage holds; arming starts from there)."""
        for h in (self.ground_contact, self.maybe_landed, self.landed):
            h.state, h.held_s = landed, 0.0

    def _accel_norm(self, accel: tuple[float, float, float], dt: float) -> float:
        f = self.accel_m_s2
        if f is None or not math.isfinite(f[0] + f[1] + f[2]):
            f = accel
        else:
            a = dt / (ACCEL_FILTER_S + dt)
            f = (f[0] + a * (accel[0] - f[0]), f[1] + a * (accel[1] - f[1]), f[2] + a * (accel[2] - f[2]))
        self.accel_m_s2 = f
        return math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])

    def update(self, landed: bool, armed: bool, mode: FlightMode, descending: bool, thrust_n: float,
               hover_n: float, min_n: float, accel_m_s2: tuple[float, float, float],
               gyro_rad_s: tuple[float, float, float], gravity_m_s2: float, dt: float) -> Landing:
        """One step. ``descending``: a climb-rate setpoint down (AUTO.LAND, ALTCTL's stick down); ``thrust_n``
        the collective the mode asks for; ``accel_m_s2`` and ``gyro_rad_s`` this sample's (body)."""
        f = self._accel_norm(accel_m_s2, dt)
        if not math.isfinite(f):
            return Landing.NO_CHANGE
        free = self.freefall.update(f < FREEFALL_ACCEL_M_S2, dt)
        at_rest = abs(f - gravity_m_s2) < REST_ACCEL_TOL_M_S2
        if not armed:
            resting = landed or (at_rest and not free)
            self.reset(resting)
            return Landing.AT_REST if resting and not landed else Landing.NO_CHANGE
        widen = WIDEN if self.maybe_landed.state else 1.0
        climb_rate_mode = mode in CLIMB_RATE_MODES
        # Ground contact: low thrust, a descent asked for (climb-rate modes, until maybe landed), no movement.
        contact = thrust_n <= min_n + (hover_n - min_n) * LOW_THRUST_FRAC and at_rest
        if climb_rate_mode and not (self.maybe_landed.state or self.landed.state):
            contact = contact and descending
        contact = self.ground_contact.update(contact, dt)
        # Maybe landed: ground contact held, least thrust, no free fall, no roll/pitch rotation.
        least = (min_n + (hover_n - min_n) * MIN_THRUST_FRAC if climb_rate_mode
                 else MANUAL_MIN_THRUST_MG * hover_n)
        at_least = thrust_n <= least
        gx, gy = gyro_rad_s[0], gyro_rad_s[1]
        still = gx * gx + gy * gy <= (ROT_MAX_RAD_S * widen) ** 2
        maybe = contact and at_least and not free and still
        maybe = self.maybe_landed.update(maybe, dt)
        now_landed = self.landed.update(maybe, dt)
        if landed and not maybe:
            return Landing.LIFTOFF
        if not landed and now_landed:
            return Landing.TOUCHDOWN
        return Landing.NO_CHANGE


def landed_state(landed: bool, mode: FlightMode) -> LandedState:
    """EXTENDED_SYS_STATE's landed state: on the ground, or in the air taking off, landing or flying."""
    if landed:
        return LandedState.ON_GROUND
    if mode == FlightMode.TAKEOFF:
        return LandedState.TAKEOFF
    if mode == FlightMode.LAND:
        return LandedState.LANDING
    return LandedState.IN_AIR
