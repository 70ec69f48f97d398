"""Control allocation for a quadrotor ("allocator controller", paper sec 3).

Collective thrust and body torques -> four rotor thrusts -> normalised rotor
speed commands. Rotor thrusts are limited to [0, T_max]; when everything does
not fit, roll/pitch torque wins over collective and yaw comes last
(airmode-like): during a flip the collective is cut to ~0.2 mg and plain
clipping would starve the torque (paper-notes "Allocation"). The torque and
thrust actually delivered are returned so the ESO is fed what the rotors will
produce, not what was asked.

Rotors are in the layout's canonical order (counter-clockwise pair, then
clockwise pair: autopilot/core/rotor_layout.py), which for PX4's quad-X is
its output order; the flight core maps to and from output indices.

Commands are rotor speed fractions u = Omega / Omega_max, since thrust is
k_f Omega^2 and the plant (like PX4's Gazebo motor model) maps a command
linearly to rotor speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.core.frames import Vec3
from autopilot.core.vehicle import Vehicle


# Built every control step: plain slots (frozen costs ~2x per construction); treat as immutable.
@dataclass(slots=True)
class Allocation:
    motor_cmd: tuple[float, float, float, float]  # normalised [0, 1], canonical rotor order
    thrust_n: float  # collective delivered
    torque_nm: Vec3  # torque delivered, body FRD
    saturated: bool  # something was cut to fit


def _span(a1: float, a2: float, a3: float, a4: float, b1: float, b2: float, b3: float, b4: float
          ) -> tuple[float, float]:
    """(max of the a, min of the b) with plain comparisons: the builtins cost more than the work.
    Ties go to the first, as with max() and min()."""
    lo = a2 if a2 > a1 else a1
    lo2 = a4 if a4 > a3 else a3
    hi = b2 if b2 < b1 else b1
    hi2 = b4 if b4 < b3 else b3
    return (lo2 if lo2 > lo else lo), (hi2 if hi2 < hi else hi)


class Allocator:
    """The layout's split written out: allocate runs every control step.

    Canonical rotors 1, 2 (the CCW pair) at +-p and 3, 4 (the CW pair) at +-q
    (vehicle.layout): rotor 2's roll/pitch share is minus rotor 1's, rotor 4's
    minus rotor 3's, and yaw adds +ys to the first pair and -ys to the second.
    The symmetry halves the per-rotor arithmetic.
    """

    __slots__ = ("_r1x", "_r1y", "_r3x", "_r3y", "_px", "_py", "_qx", "_qy", "_km", "_tmax", "_lo0", "_hi0",
                 "_inv_tmax")

    def __init__(self, vehicle: Vehicle) -> None:
        lay = vehicle.layout
        (self._r1x, self._r1y), (self._r3x, self._r3y) = lay.r1_coef, lay.r3_coef
        (self._px, self._py), (self._qx, self._qy) = lay.p_m, lay.q_m
        self._km = vehicle.torque_coef_m
        self._tmax = vehicle.rotor_thrust_max_n
        self._lo0 = (0.0, 0.0, 0.0, 0.0)
        self._hi0 = (self._tmax,) * 4
        self._inv_tmax = 1.0 / self._tmax  # (a division costs five products: CPython 3.11 does not specialise it)

    @property
    def rotor_thrust_max_n(self) -> float:
        return self._tmax

    def allocate(self, thrust_n: float, torque_nm: Vec3,
                 bounds_n: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
                 airmode: bool = True) -> Allocation:
        """Rotor targets for a collective (N) and torque (N m) within per-rotor thrust bounds.

        ``bounds_n`` = (lo, hi) per rotor, what the rotors can reach over the
        next interval (from the motor model); default [0, T_max].
        """
        tx, ty, tz = torque_nm
        if not math.isfinite(thrust_n + tx + ty + tz):
            return Allocation((0.0, 0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), True)
        # Far beyond any rotor's reach either way; clamping first keeps the arithmetic finite.
        big = 1e6
        thrust_n = thrust_n if thrust_n < big else big
        # (Unchained comparisons: CPython 3.11 specialises only those for floats.)
        tx = tx if -big < tx and tx < big else math.copysign(big, tx)
        ty = ty if -big < ty and ty < big else math.copysign(big, ty)
        tz = tz if -big < tz and tz < big else math.copysign(big, tz)
        km, tmax = self._km, self._tmax
        lo, hi = bounds_n if bounds_n is not None else (self._lo0, self._hi0)
        l1, l2, l3, l4 = lo
        h1, h2, h3, h4 = hi
        # Roll/pitch share of each rotor, from tau_x = sum(-y_i T_i), tau_y = sum(x_i T_i).
        r1 = self._r1x * tx + self._r1y * ty
        r3 = self._r3x * tx + self._r3y * ty
        r2, r4 = -r1, -r3
        saturated = False
        # The collectives that fit (_span, written out: it runs every step): max of lo_i - r_i, min of hi_i - r_i.
        a1, a2, a3, a4, b1, b2, b3, b4 = l1 - r1, l2 - r2, l3 - r3, l4 - r4, h1 - r1, h2 - r2, h3 - r3, h4 - r4
        c_lo, lo2, c_hi, hi2 = (a2 if a2 > a1 else a1), (a4 if a4 > a3 else a3), (b2 if b2 < b1 else b1), \
            (b4 if b4 < b3 else b3)
        c_lo, c_hi = (lo2 if lo2 > c_lo else c_lo), (hi2 if hi2 < c_hi else c_hi)
        if c_lo > c_hi:
            # No collective fits: the largest k < 1 with lo_i - k r_i <= hi_j - k r_j for all pairs.
            # Pair (a, b), d = r_b - r_a: d > 0 meets at (hi_b - lo_a) / d, d < 0 at (hi_a - lo_b) / -d.
            k = 1.0
            for d, up, down in ((-2.0 * r1, h2 - l1, h1 - l2), (r3 - r1, h3 - l1, h1 - l3),
                                (-r3 - r1, h4 - l1, h1 - l4), (r3 + r1, h3 - l2, h2 - l3),
                                (r1 - r3, h4 - l2, h2 - l4), (-2.0 * r3, h4 - l3, h3 - l4)):
                if d > 1e-12:
                    kk = up / d
                elif d < -1e-12:
                    kk = down / -d
                else:
                    continue
                if kk < k:
                    k = kk
            k = k if k > 0.0 else 0.0
            r1, r3 = r1 * k, r3 * k
            r2, r4 = -r1, -r3
            saturated = True
            c_lo, c_hi = _span(l1 - r1, l2 - r2, l3 - r3, l4 - r4, h1 - r1, h2 - r2, h3 - r3, h4 - r4)
        # Airmode: slide the collective so the roll/pitch demand fits.
        c = 0.25 * thrust_n if thrust_n > 0.0 else 0.0
        if c < c_lo and not airmode:
            # On or near the ground, raising the collective for torque lifts the vehicle
            # off again (a touchdown's jolt asks for a lot of torque): shrink the torque.
            k = 1.0
            for r, lo_i in ((r1, l1), (r2, l2), (r3, l3), (r4, l4)):
                if r < 0.0 and c + r < lo_i:
                    kk = (c - lo_i) / -r
                    k = min(k, kk if kk > 0.0 else 0.0)
            r1, r3 = r1 * k, r3 * k
            r2, r4 = -r1, -r3
            c_lo, saturated = c, True
        if c < c_lo:
            c, saturated = c_lo, True
        elif c > c_hi:
            c, saturated = (c_hi if c_hi > c_lo else c_lo), True
        # Yaw last: the largest fraction of it that keeps every rotor in range.
        # Rotors 1 and 2 take +ys, rotors 3 and 4 -ys.
        ys = tz / (4.0 * km) if km > 0.0 else 0.0
        b1, b2, b3, b4 = c + r1, c + r2, c + r3, c + r4
        t1, t2, t3, t4 = b1 + ys, b2 + ys, b3 - ys, b4 - ys
        if not (l1 <= t1 and t1 <= h1 and l2 <= t2 and t2 <= h2 and l3 <= t3 and t3 <= h3 and l4 <= t4
                and t4 <= h4):
            k = 1.0
            if ys > 0.0:  # 1 and 2 may pass their top, 3 and 4 their bottom
                if t1 > h1:
                    k = (h1 - b1) / ys
                if t2 > h2:
                    kk = (h2 - b2) / ys
                    k = kk if kk < k else k
                if t3 < l3:
                    kk = (l3 - b3) / -ys
                    k = kk if kk < k else k
                if t4 < l4:
                    kk = (l4 - b4) / -ys
                    k = kk if kk < k else k
            elif ys < 0.0:
                if t1 < l1:
                    k = (l1 - b1) / ys
                if t2 < l2:
                    kk = (l2 - b2) / ys
                    k = kk if kk < k else k
                if t3 > h3:
                    kk = (h3 - b3) / -ys
                    k = kk if kk < k else k
                if t4 > h4:
                    kk = (h4 - b4) / -ys
                    k = kk if kk < k else k
            if k < 1.0:
                saturated = True
                k = k if k > 0.0 else 0.0
            ky = k * ys
            t1, t2, t3, t4 = b1 + ky, b2 + ky, b3 - ky, b4 - ky
        # Round-off can step a hair outside [0, T_max]; the sqrt below must not see it.
        t1 = 0.0 if t1 < 0.0 else (tmax if t1 > tmax else t1)
        t2 = 0.0 if t2 < 0.0 else (tmax if t2 > tmax else t2)
        t3 = 0.0 if t3 < 0.0 else (tmax if t3 > tmax else t3)
        t4 = 0.0 if t4 < 0.0 else (tmax if t4 > tmax else t4)
        inv = self._inv_tmax
        sq = math.sqrt
        d12, d34 = t1 - t2, t3 - t4
        delivered = (-(self._py * d12 + self._qy * d34), self._px * d12 + self._qx * d34,
                     km * ((t1 + t2) - (t3 + t4)))
        return Allocation((sq(t1 * inv), sq(t2 * inv), sq(t3 * inv), sq(t4 * inv)), t1 + t2 + t3 + t4,
                          delivered, saturated)

    def torque_of(self, thrusts: tuple[float, float, float, float]) -> Vec3:
        """Body torque (N m) of four rotor thrusts (N, canonical order): arm moments about x and y, drag
        torques about z."""
        t1, t2, t3, t4 = thrusts
        d12, d34 = t1 - t2, t3 - t4
        return (-(self._py * d12 + self._qy * d34), self._px * d12 + self._qx * d34,
                self._km * ((t1 + t2) - (t3 + t4)))
