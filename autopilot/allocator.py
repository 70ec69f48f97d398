"""Control allocation for an X quadrotor ("allocator controller", paper sec 3).

Collective thrust and body torques -> four rotor thrusts -> normalised rotor
speed commands in PX4's quad-X order. Rotor thrusts are limited to
[0, T_max]; when everything does not fit, roll/pitch torque wins over
collective and yaw comes last (airmode-like): during a flip the collective
is cut to ~0.2 mg and plain clipping would starve the torque (paper-notes
"Allocation"). The torque and thrust actually delivered are returned so the
ESO is fed what the rotors will produce, not what was asked.

Commands are rotor speed fractions u = Omega / Omega_max, since thrust is
k_f Omega^2 and the plant (like PX4's Gazebo motor model) maps a command
linearly to rotor speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.frames import Vec3
from autopilot.vehicle import Vehicle


# Built every control step: plain slots (frozen costs ~2x per construction); treat as immutable.
@dataclass(slots=True)
class Allocation:
    motor_cmd: tuple[float, float, float, float]  # normalised [0, 1], PX4 quad-X order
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
    """Per-rotor geometry as plain floats in slots: allocate runs every control step."""

    __slots__ = ("_a", "_km", "_tmax", "_pos", "_yaw", "_signs", "_lo0", "_hi0", "_geom")

    def __init__(self, vehicle: Vehicle) -> None:
        self._a = vehicle.arm_length_m / math.sqrt(2.0)
        self._km = vehicle.torque_coef_m
        self._tmax = vehicle.rotor_thrust_max_n
        self._pos = vehicle.rotor_positions_m()
        self._yaw = vehicle.rotor_yaw_signs()
        self._signs = tuple((p[0] / self._a, p[1] / self._a) for p in self._pos)
        self._lo0 = (0.0, 0.0, 0.0, 0.0)
        self._hi0 = (self._tmax,) * 4
        (sx1, sy1), (sx2, sy2), (sx3, sy3), (sx4, sy4) = self._signs
        # Everything allocate() needs, in the order it unpacks it.
        self._geom = (sx1, sy1, sx2, sy2, sx3, sy3, sx4, sy4, 1.0 / (4.0 * self._a), *self._yaw,
                      *(p[0] for p in self._pos), *(p[1] for p in self._pos), self._km, self._tmax)

    @property
    def rotor_thrust_max_n(self) -> float:
        return self._tmax

    def allocate(self, thrust_n: float, torque_nm: Vec3,
                 bounds_n: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
                 airmode: bool = True) -> Allocation:
        """Rotor targets for a collective (N) and torque (N m) within per-rotor thrust bounds.

        ``bounds_n`` = (lo, hi) per rotor, what the rotors can reach over the
        next interval (from the motor model); default [0, T_max]. Unrolled over
        the four rotors: this runs every control step.
        """
        tx, ty, tz = torque_nm
        if not math.isfinite(thrust_n + tx + ty + tz):
            return Allocation((0.0, 0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), True)
        # Far beyond any rotor's reach either way; clamping first keeps the arithmetic finite.
        big = 1e6
        thrust_n = thrust_n if thrust_n < big else big
        tx = tx if -big < tx < big else math.copysign(big, tx)
        ty = ty if -big < ty < big else math.copysign(big, ty)
        tz = tz if -big < tz < big else math.copysign(big, tz)
        (sx1, sy1, sx2, sy2, sx3, sy3, sx4, sy4, k4a, s1, s2, s3, s4,
         px1, px2, px3, px4, py1, py2, py3, py4, km, tmax) = self._geom
        lo, hi = bounds_n if bounds_n is not None else (self._lo0, self._hi0)
        l1, l2, l3, l4 = lo
        h1, h2, h3, h4 = hi
        # Roll/pitch share of each rotor: tau_x = sum(-y_i T_i), tau_y = sum(x_i T_i).
        r1 = (sx1 * ty - sy1 * tx) * k4a
        r2 = (sx2 * ty - sy2 * tx) * k4a
        r3 = (sx3 * ty - sy3 * tx) * k4a
        r4 = (sx4 * ty - sy4 * tx) * k4a
        saturated = False
        c_lo, c_hi = _span(l1 - r1, l2 - r2, l3 - r3, l4 - r4, h1 - r1, h2 - r2, h3 - r3, h4 - r4)
        if c_lo > c_hi:
            # No collective fits: the largest k < 1 with lo_i - k r_i <= hi_j - k r_j for all pairs.
            k = 1.0
            for ra, rb, la, ha, lb, hb in ((r1, r2, l1, h1, l2, h2), (r1, r3, l1, h1, l3, h3),
                                           (r1, r4, l1, h1, l4, h4), (r2, r3, l2, h2, l3, h3),
                                           (r2, r4, l2, h2, l4, h4), (r3, r4, l3, h3, l4, h4)):
                d = rb - ra
                if d > 1e-12:
                    kk = (hb - la) / d  # b's top meets a's bottom as the torque grows
                elif d < -1e-12:
                    kk = (ha - lb) / (ra - rb)
                else:
                    continue
                if kk < k:
                    k = kk
            k = k if k > 0.0 else 0.0
            r1, r2, r3, r4 = r1 * k, r2 * k, r3 * k, r4 * k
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
            r1, r2, r3, r4 = r1 * k, r2 * k, r3 * k, r4 * k
            c_lo, saturated = c, True
        if c < c_lo:
            c, saturated = c_lo, True
        elif c > c_hi:
            c, saturated = (c_hi if c_hi > c_lo else c_lo), True
        # Yaw last: the largest fraction of it that keeps every rotor in range.
        ys = tz / (4.0 * km) if km > 0 else 0.0
        b1, b2, b3, b4 = c + r1, c + r2, c + r3, c + r4
        y1, y2, y3, y4 = s1 * ys, s2 * ys, s3 * ys, s4 * ys
        if l1 <= b1 + y1 <= h1 and l2 <= b2 + y2 <= h2 and l3 <= b3 + y3 <= h3 and l4 <= b4 + y4 <= h4:
            ky = ys
        else:
            # Per rotor: the fraction of its yaw share that keeps it in range (unrolled).
            k = 1.0
            if y1 > 0.0 and b1 + y1 > h1:
                k = (h1 - b1) / y1
            elif y1 < 0.0 and b1 + y1 < l1:
                k = (l1 - b1) / y1
            if y2 > 0.0 and b2 + y2 > h2:
                kk = (h2 - b2) / y2
                k = kk if kk < k else k
            elif y2 < 0.0 and b2 + y2 < l2:
                kk = (l2 - b2) / y2
                k = kk if kk < k else k
            if y3 > 0.0 and b3 + y3 > h3:
                kk = (h3 - b3) / y3
                k = kk if kk < k else k
            elif y3 < 0.0 and b3 + y3 < l3:
                kk = (l3 - b3) / y3
                k = kk if kk < k else k
            if y4 > 0.0 and b4 + y4 > h4:
                kk = (h4 - b4) / y4
                k = kk if kk < k else k
            elif y4 < 0.0 and b4 + y4 < l4:
                kk = (l4 - b4) / y4
                k = kk if kk < k else k
            if k < 1.0:
                saturated = True
                k = k if k > 0.0 else 0.0
            ky = k * ys
        t1, t2, t3, t4 = b1 + s1 * ky, b2 + s2 * ky, b3 + s3 * ky, b4 + s4 * ky
        # Round-off can step a hair outside [0, T_max]; the sqrt below must not see it.
        t1 = 0.0 if t1 < 0.0 else (tmax if t1 > tmax else t1)
        t2 = 0.0 if t2 < 0.0 else (tmax if t2 > tmax else t2)
        t3 = 0.0 if t3 < 0.0 else (tmax if t3 > tmax else t3)
        t4 = 0.0 if t4 < 0.0 else (tmax if t4 > tmax else t4)
        inv = 1.0 / tmax
        sq = math.sqrt
        # Delivered torque, as torque_from_thrusts computes it (written out here).
        delivered = (-(py1 * t1 + py2 * t2 + py3 * t3 + py4 * t4), px1 * t1 + px2 * t2 + px3 * t3 + px4 * t4,
                     km * (s1 * t1 + s2 * t2 + s3 * t3 + s4 * t4))
        return Allocation((sq(t1 * inv), sq(t2 * inv), sq(t3 * inv), sq(t4 * inv)), t1 + t2 + t3 + t4,
                          delivered, saturated)

    def torque_of(self, thrusts: tuple[float, float, float, float]) -> Vec3:
        """Body torque of four rotor thrusts (N): arm moments and drag torques, written out."""
        t1, t2, t3, t4 = thrusts
        g = self._geom
        py1, py2, py3, py4 = g[17], g[18], g[19], g[20]
        return (-(py1 * t1 + py2 * t2 + py3 * t3 + py4 * t4), g[13] * t1 + g[14] * t2 + g[15] * t3 + g[16] * t4,
                g[21] * (g[9] * t1 + g[10] * t2 + g[11] * t3 + g[12] * t4))
