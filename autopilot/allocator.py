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
from autopilot.motor_model import torque_from_thrusts
from autopilot.vehicle import Vehicle


@dataclass(frozen=True, slots=True)
class Allocation:
    motor_cmd: tuple[float, float, float, float]  # normalised [0, 1], PX4 quad-X order
    thrust_n: float  # collective delivered
    torque_nm: Vec3  # torque delivered, body FRD
    saturated: bool  # something was cut to fit


class Allocator:
    __slots__ = ("_a", "_km", "_tmax", "_pos", "_yaw", "_signs", "_lo0", "_hi0")

    def __init__(self, vehicle: Vehicle) -> None:
        self._a = vehicle.arm_length_m / math.sqrt(2.0)
        self._km = vehicle.torque_coef_m
        self._tmax = vehicle.rotor_thrust_max_n
        self._pos = vehicle.rotor_positions_m()
        self._yaw = vehicle.rotor_yaw_signs()
        self._signs = tuple((p[0] / self._a, p[1] / self._a) for p in self._pos)
        self._lo0 = (0.0, 0.0, 0.0, 0.0)
        self._hi0 = (self._tmax,) * 4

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
        if not (math.isfinite(thrust_n) and all(math.isfinite(t) for t in torque_nm)):
            return Allocation((0.0, 0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), True)
        # Far beyond any rotor's reach either way; clamping first keeps the arithmetic finite.
        thrust_n = min(thrust_n, 1e6)
        torque_nm = (max(-1e6, min(1e6, torque_nm[0])), max(-1e6, min(1e6, torque_nm[1])),
                     max(-1e6, min(1e6, torque_nm[2])))
        tmax = self._tmax
        lo, hi = bounds_n if bounds_n is not None else (self._lo0, self._hi0)
        inv4a = 1.0 / (4.0 * self._a)
        tx, ty, tz = torque_nm
        # Roll/pitch share of each rotor: tau_x = sum(-y_i T_i), tau_y = sum(x_i T_i).
        rp = [(-sy * tx + sx * ty) * inv4a for sx, sy in self._signs]
        # Largest k <= 1 such that some collective fits every rotor: for each pair,
        # lo_i - k rp_i <= hi_j - k rp_j.
        k = 1.0
        for i in range(4):
            for j in range(4):
                d = rp[j] - rp[i]
                if d > 1e-12:
                    k = min(k, (hi[j] - lo[i]) / d)
        saturated = k < 1.0
        k = max(k, 0.0)
        if saturated:
            rp = [r * k for r in rp]
        # Airmode: slide the collective so the roll/pitch demand fits.
        c = 0.25 * max(thrust_n, 0.0)
        c_lo = max(lo[i] - rp[i] for i in range(4))
        c_hi = min(hi[i] - rp[i] for i in range(4))
        if c < c_lo and not airmode:
            # On or near the ground, raising the collective for torque lifts the vehicle
            # off again (a touchdown's jolt asks for a lot of torque): shrink the torque.
            k = 1.0
            for i in range(4):
                if c + rp[i] < lo[i] and rp[i] < 0.0:
                    k = min(k, max(0.0, (c - lo[i]) / -rp[i]))
            rp = [r * k for r in rp]
            c_lo, saturated = c, True
        if c < c_lo:
            c, saturated = c_lo, True
        elif c > c_hi:
            c, saturated = max(c_hi, c_lo), True
        # Yaw last: the largest fraction of it that keeps every rotor in range.
        yaw = [s * tz / (4.0 * self._km) if self._km > 0 else 0.0 for s in self._yaw]
        k = 1.0
        for i in range(4):
            base = c + rp[i]
            y = yaw[i]
            if y > 0 and base + y > hi[i]:
                k = min(k, (hi[i] - base) / y)
            elif y < 0 and base + y < lo[i]:
                k = min(k, (lo[i] - base) / y)
        if k < 1.0:
            saturated = True
            k = max(k, 0.0)
        thrusts = tuple(min(max(c + rp[i] + k * yaw[i], 0.0), tmax) for i in range(4))
        inv = 1.0 / tmax
        cmd = tuple(math.sqrt(t * inv) for t in thrusts)
        delivered = torque_from_thrusts(thrusts, self._pos, self._yaw, self._km)  # type: ignore[arg-type]
        return Allocation(cmd, sum(thrusts), delivered, saturated)  # type: ignore[arg-type]

    def torque_of(self, thrusts: tuple[float, float, float, float]) -> Vec3:
        return torque_from_thrusts(thrusts, self._pos, self._yaw, self._km)
