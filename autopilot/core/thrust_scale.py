"""Thrust effectiveness in flight: the specific force the accelerometer measures against the thrust modelled.

Not in the paper; PX4's hover thrust estimator (MPC_USE_HTE) plays this part. The collective the modes ask for
is in newtons through the controller's model: its mass, thrust coefficient and a nominal pack. A heavier
vehicle, weaker props or a sagging pack make every newton asked a fraction of one. The altitude loop's
integrator makes that up in a steady hover, but a flip's climb and rotation fly a fixed collective (paper sec
4.2: 1.8 and 0.2 m g) and lose height by the mismatch (issue 13's campaign: 1.1-2.6 m for a 10 % heavy vehicle
on a half-empty pack, against the 1 m limit).

The body-z specific force is -T/m at any attitude (thrust is along body z, the model has no drag), so

    scale = sum(-a_z m_model T_model) / sum(T_model^2)

over the samples with a useful thrust, with forgetting (``MEMORY_S``), is the true thrust per modelled newton.
Only near-hover samples count: body rates below ``RATE_MAX_RAD_S`` and rotor commands within
``SPREAD_MAX`` of each other. In a flip the torque drives rotors into their limits and the pack's sag
unevenly, and over a lossy link the rotors hold commands the model never saw: the scale read there
drifted to 1.1 and a lossy double flip turned 820 deg.
T_model is the collective the motor model predicted for the interval the sample closes (its lag, and with
ESC telemetry the measured rotors). The vibration's tones average out over the memory; a prior of
``PRIOR_S`` of hover at scale 1 keeps the first samples from deciding alone. The core divides the collective
it is asked for by the scale.

It learns once in BLOCK samples, from their mean specific force and the mean thrust of the middle two, weighed
BLOCK dt: PX4's estimator runs at the position loop's rate, and a pack sags over seconds. The mean, not one
sample, so that the rotors' vibration does not fold down to a steady offset.
"""

from __future__ import annotations

import math

MEMORY_S = 0.2  # forgetting: a pack sags over seconds, and the campaign's flip climbs 0.1 s after the start
PRIOR_S = 0.02  # weight of the scale-1 prior, as this much hover
THRUST_MIN_MG = 0.3  # samples with less modelled thrust than this (x weight) are left out: idle, a flip's cut
RATE_MAX_RAD_S = 1.0  # as the attitude estimator's accelerometer gate
SPREAD_MAX = 0.3  # largest difference between rotor commands (fractions) of a collective sample
SCALE_LIMITS = (0.6, 1.6)  # a scale outside is not a vehicle the model describes: clamped
BLOCK = 4  # samples per learning step (module docstring)
Quad = tuple[float, float, float, float]


class ThrustScale:
    """``update`` once per sample, then ``push_thrust``; ``scale`` is the measured thrust per modelled newton (1: as
    modelled)."""

    __slots__ = ("mass_kg", "_weight_n", "_s_at", "_s_tt", "_prev_n", "_dt_s", "_keep", "scale", "_n", "_az_sum")

    def __init__(self, mass_kg: float, gravity_m_s2: float) -> None:
        self.mass_kg = mass_kg
        self._weight_n = mass_kg * gravity_m_s2
        self._dt_s = -1.0
        self._keep = 1.0
        self.reset()

    def reset(self) -> None:
        w2 = self._weight_n * self._weight_n
        self._s_tt = w2 * PRIOR_S
        self._s_at = self._s_tt
        self._prev_n = 0.0
        self.scale = 1.0
        self._n = 0  # samples in the block so far, and their specific force's sum
        self._az_sum = 0.0

    def restart_block(self) -> None:
        """The next sample starts a block (arming: its phase does not depend on the samples before), the one in
        progress dropped; the scale learnt is kept."""
        self._n, self._az_sum = 0, 0.0

    def push_thrust(self, thrusts_n: Quad, cmd: Quad) -> None:
        """The rotors' thrusts (N) the motor model predicts over the coming interval, and the commands sent
        (fractions). Only the block's middle two intervals are read: their mean is the block's for a thrust
        that moves linearly (the last one's, 1.5 samples late, read a rising collective's scale 1.5 % low).
        A block is left out unless both have their commands within SPREAD_MAX of each other."""
        n = self._n
        if n == 1:  # (BLOCK 4: the intervals the block's samples close were pushed at n = 0, 1, 2, 3)
            t1, t2, t3, t4 = thrusts_n
            self._prev_n = t1 + t2 + t3 + t4 if max(cmd) - min(cmd) < SPREAD_MAX else -math.inf
        elif n == 2:
            t1, t2, t3, t4 = thrusts_n
            self._prev_n = 0.5 * (self._prev_n + (t1 + t2 + t3 + t4)) if max(cmd) - min(cmd) < SPREAD_MAX \
                else -math.inf

    def update(self, accel_z_m_s2: float, dt_s: float, gyro_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0),
               learn: bool = True) -> float:
        """The sample closing the interval of the last pushed thrust, and its body rate (rad/s); returns the
        scale. ``learn`` False (on or near the ground) keeps the scale as it is."""
        n = self._n + 1
        total = self._az_sum + accel_z_m_s2
        if n < BLOCK:
            self._n, self._az_sum = n, total
            return self.scale
        self._n, self._az_sum = 0, 0.0
        t = self._prev_n
        az = total / BLOCK  # a non-finite sample leaves this block out
        gx, gy, gz = gyro_rad_s
        if (not learn or not (t > THRUST_MIN_MG * self._weight_n) or not math.isfinite(az) or dt_s <= 0.0
                or not gx * gx + gy * gy + gz * gz < RATE_MAX_RAD_S * RATE_MAX_RAD_S):
            return self.scale
        dt_s = BLOCK * dt_s  # the block's weight
        if dt_s != self._dt_s:
            self._keep = math.exp(-dt_s / MEMORY_S)
            self._dt_s = dt_s
        k = self._keep
        # Each block weighs its time: the sums are in N^2 s, as the prior's.
        self._s_at = k * self._s_at + dt_s * (-az * self.mass_kg) * t
        self._s_tt = k * self._s_tt + dt_s * t * t
        s = self._s_at / self._s_tt
        lo, hi = SCALE_LIMITS
        self.scale = lo if s < lo else (hi if s > hi else s)
        return self.scale
