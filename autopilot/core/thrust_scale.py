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
"""

from __future__ import annotations

import math

MEMORY_S = 0.2  # forgetting: a pack sags over seconds, and the campaign's flip climbs 0.1 s after the start
PRIOR_S = 0.02  # weight of the scale-1 prior, as this much hover
THRUST_MIN_MG = 0.3  # samples with less modelled thrust than this (x weight) are left out: idle, a flip's cut
RATE_MAX_RAD_S = 1.0  # as the attitude estimator's accelerometer gate
SPREAD_MAX = 0.3  # largest difference between rotor commands (fractions) of a collective sample
SCALE_LIMITS = (0.6, 1.6)  # a scale outside is not a vehicle the model describes: clamped


class ThrustScale:
    """``update`` once per sample; ``scale`` is the measured thrust per modelled newton (1: as modelled)."""

    __slots__ = ("mass_kg", "_weight_n", "_s_at", "_s_tt", "_prev_n", "_dt_s", "_keep", "scale")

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

    def push_thrust(self, thrust_n: float, cmd_spread: float) -> None:
        """The collective the motor model predicts over the coming interval (N), and the spread of the
        commands sent (max - min, fractions); a sample is left out unless the spread is below SPREAD_MAX."""
        self._prev_n = thrust_n if cmd_spread < SPREAD_MAX else 0.0

    def update(self, accel_z_m_s2: float, dt_s: float, rate_sq: float = 0.0, learn: bool = True) -> float:
        """The sample closing the interval of the last pushed thrust, and its |w|^2 (rad^2/s^2); returns the
        scale. ``learn`` False (on or near the ground) keeps the scale as it is."""
        t = self._prev_n
        if (not learn or not (t > THRUST_MIN_MG * self._weight_n) or not math.isfinite(accel_z_m_s2) or dt_s <= 0.0
                or not rate_sq < RATE_MAX_RAD_S * RATE_MAX_RAD_S):
            return self.scale
        if dt_s != self._dt_s:
            self._keep = math.exp(-dt_s / MEMORY_S)
            self._dt_s = dt_s
        k = self._keep
        # Each sample weighs dt: the sums are in N^2 s, as the prior's.
        self._s_at = k * self._s_at + dt_s * (-accel_z_m_s2 * self.mass_kg) * t
        self._s_tt = k * self._s_tt + dt_s * t * t
        s = self._s_at / self._s_tt
        lo, hi = SCALE_LIMITS
        self.scale = lo if s < lo else (hi if s > hi else s)
        return self.scale
