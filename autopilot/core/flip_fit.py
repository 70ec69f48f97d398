"""Whether a flip fits the vehicle before it starts, and how far it has turned while it runs (issue 14).

Not in the paper, whose flip is sized for its one vehicle. ``check_flip_fits``
refuses a flip the airframe cannot fly:

- **Torque authority.** Eq 14's ramps ask for a constant angular acceleration
  w_max / D (D the shorter ramp). The axis gives at most tau_max / J (the
  allocator's torque bound with the other axes at zero), and the law needs
  room on top to correct errors: a flip asking more than
  ``AUTHORITY_FRACTION`` of it is refused. (A RotorPy trial asked 50 rad/s^2
  of a ~68 rad/s^2 axis: the torque sat at its bound, the rate overshot to
  18.8 rad/s and the vehicle turned 448 deg for 360.)
- **Height.** During the climb the collective is FLIP_THR_ELEV m g; during
  the rotation the thrust turns with the body, so over whole turns it lifts
  nothing on average and the vehicle falls freely from the climb's speed.
  After the rotation it stops its fall at half the collective's reserve,
  (T_max / m g - 1) g / 2. The lowest point so estimated must stay
  ``CLEARANCE_M`` above the ground.

``RotationWatch`` integrates the body rate about the flip's axis from the
start, over the samples' own times: ``over`` says the vehicle has turned
more than ``OVER_ROTATION_RAD`` beyond the command (abort to level),
``within`` whether the end is within ``COMPLETE_RAD`` of it (only then is
the flip "complete"). ``gap_trust_s`` is the longest gap in the samples
after which that count is still good to ``COMPLETE_RAD``: a longer one
aborts the flip to level recovery.
"""

from __future__ import annotations

import math

from autopilot.core.flip import FlipSpec
from autopilot.core.flip_runner import FlipRefused
from autopilot.core.frames import Vec3

AUTHORITY_FRACTION = 0.7
CLEARANCE_M = 1.0
OVER_ROTATION_RAD = math.radians(30.0)
COMPLETE_RAD = math.radians(10.0)


def lowest_height_m(spec: FlipSpec, altitude_m: float, gravity_m_s2: float, thrust_max_mg: float) -> float:
    """The estimated lowest height of the flip started at ``altitude_m`` (see the module docstring)."""
    g = gravity_m_s2
    t0, t1, _, _, t4, _ = spec.times_s()
    climb_s, turn_s = t1 - t0, t4 - t1
    a_climb = (spec.thrust_elevation - 1.0) * g
    v0 = a_climb * climb_s  # up at the rotation's start
    h_start = altitude_m + 0.5 * a_climb * climb_s * climb_s
    v_end = v0 - g * turn_s
    h_end = h_start + v0 * turn_s - 0.5 * g * turn_s * turn_s
    if v0 < 0.0:  # falling from the start of the rotation (a climb below 1 g)
        h_end = min(h_end, h_start)
    stop = 0.5 * (thrust_max_mg - 1.0) * g
    drop = v_end * v_end / (2.0 * stop) if v_end < 0.0 and stop > 0.0 else (math.inf if v_end < 0.0 else 0.0)
    return min(altitude_m, h_start, h_end - drop)


def check_flip_fits(spec: FlipSpec, accel_max_rad_s2: Vec3, altitude_m: float, gravity_m_s2: float,
                    thrust_max_mg: float) -> None:
    """Raise FlipRefused, with the numbers, for a flip past the axis's authority or too low for its fall."""
    need = spec.rate_max_rad_s / min(spec.ramp_up_s, spec.ramp_down_s)
    have = accel_max_rad_s2[spec.axis]
    if not need <= AUTHORITY_FRACTION * have:
        raise FlipRefused(f"needs {need:.0f} rad/s^2 on axis {'rpy'[spec.axis]}, more than "
                          f"{AUTHORITY_FRACTION:.0%} of the {have:.0f} it has: raise the ramp time or lower the rate")
    low = lowest_height_m(spec, altitude_m, gravity_m_s2, thrust_max_mg)
    if not low >= CLEARANCE_M:
        raise FlipRefused(f"the rotation would fall to {low:.1f} m, below {CLEARANCE_M:g} m: climb higher")


def gap_trust_s(accel_max_rad_s2: float) -> float:
    """The longest gap in the IMU samples a flip flies on through, on an axis of authority ``accel_max_rad_s2``.

    Across a gap the rotation is the trapezoid of the rates either side (RotationWatch, the estimator),
    exact while the torque acting is constant, as the plant's held command is. The torque the vehicle
    really had is not seen: the rate may have changed at up to the axis's authority a either way, and
    the trapezoid then misses the rotation by up to a T^2 / 4. Past COMPLETE_RAD the flip could no
    longer be told complete or not: 42 ms on the shipped vehicles' pitch (390 rad/s^2), under
    COM_IMU_LOSS_T's 50 ms."""
    if not accel_max_rad_s2 > 0.0:
        return math.inf
    return math.sqrt(4.0 * COMPLETE_RAD / accel_max_rad_s2)


class RotationWatch:
    """The rotation about the flip's axis since its start, against the command."""

    __slots__ = ("axis", "commanded_rad", "rotated_rad")

    def __init__(self, spec: FlipSpec) -> None:
        self.axis = spec.axis
        self.commanded_rad = 2.0 * math.pi * spec.turns  # signed
        self.rotated_rad = 0.0

    def update(self, rate_rad_s: Vec3, dt_s: float, since_rate_rad_s: Vec3 | None = None) -> None:
        """Turned ``dt_s`` at ``rate_rad_s``; or, given the rate of the sample before (``since_rate_rad_s``),
        the trapezoid of the two, exact across a gap in the samples while the torque acting is constant (the
        plant holds the last command)."""
        w = rate_rad_s[self.axis]
        if since_rate_rad_s is not None:
            w = 0.5 * (w + since_rate_rad_s[self.axis])
        if math.isfinite(w):
            self.rotated_rad += w * dt_s

    @property
    def over(self) -> bool:
        """Turned more than OVER_ROTATION_RAD beyond the command, in its direction."""
        return self.rotated_rad * math.copysign(1.0, self.commanded_rad) > abs(self.commanded_rad) + OVER_ROTATION_RAD

    @property
    def within(self) -> bool:
        return abs(self.rotated_rad - self.commanded_rad) <= COMPLETE_RAD

    def text(self) -> str:
        return f"{math.degrees(self.rotated_rad):+.0f} of {math.degrees(self.commanded_rad):+.0f} deg"
