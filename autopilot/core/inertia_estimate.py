"""The vehicle's roll and pitch inertia, learnt in flight from the observer's disturbance estimate.

Not in the paper: its law (eqs 9-11) and observer (eq 8) take J as known. A J model that is off by a
fraction makes the observer's zeta^ carry the mismatch (J_model - J) w_dot; the observer follows it
only as fast as the rotors let the cancelling torque act, so every step of the reference's w_d_dot (a
flip has four) costs a transient. This learns J instead, as adaptive INDI learns its control
effectiveness (Smeur, de Croon and Chu, JGCD 2016), so the mismatch is gone before the next step.

Per axis, with the observer's z = zeta^ / J_model (rad/s^2) and a regressor x, w_d_dot delayed by the
rotors' modelled lag (what the vehicle's own acceleration follows):

    z ~ (1 - J / J_model) x,  so  J_model (x - z) ~ J x,
    J^ = (sum J_model (x - z) x + P J_0) / (sum x^2 + P)

The sums take only informative samples (|x| above ``X_MIN``: a flip's ramps, a hard stick input) and
forget only when they take one, so a long hover keeps what the last flip taught. The prior P weighs as
``PRIOR_S`` of a 130 rad/s^2 flip ramp. A tone the observer has locked (autopilot/core/tone.py) is taken out
of z by the caller; one it has not averages out over the ramps. J^ stays within ``LIMITS`` of the configured J.
Learnt only while the observer's torque comes from measured rotor speeds (rate_control.RateInput): from the
motor model alone, the model's lag error rides on w_d_dot too and would be learnt as J.
"""

from __future__ import annotations

import math

from autopilot.core.frames import Vec3

X_MIN = 20.0  # rad/s^2: below it a sample says more about noise and disturbance than about J
PRIOR_S = 0.05  # the prior's weight: this long at X_REF
X_REF = 130.0  # rad/s^2: the paper flip's ramp, 26 rad/s in 0.2 s
MEMORY_S = 2.0  # of informative samples
LIMITS = (0.6, 1.6)  # J^ / J_configured
CHANGE = 0.01  # a relative change of J^ this large is handed on (the observer's state is shifted for it)
EVERY = 4  # one sample in this many steps the regressor and may be learnt from, weighing EVERY x dt: J does
# not move within a flight, a flip's ramp lasts 100 samples, and at every sample this cost 4 % of a control step


class InertiaEstimate:
    """Roll and pitch J^ (yaw stays configured: the rotors' yaw torque is drag, modelled apart)."""

    __slots__ = ("j0", "j_hat", "_x", "_sxx", "_sxy", "_alpha_tau", "_dt_s", "_lag_s", "_forget", "_given", "_k")

    def __init__(self, inertia_kg_m2: Vec3, lag_s: float) -> None:
        self.j0 = inertia_kg_m2
        self.j_hat = inertia_kg_m2
        self._given = inertia_kg_m2  # what the controller flies with now
        self._lag_s = max(lag_s, 0.0)
        self._x = [0.0, 0.0]
        prior = X_REF * X_REF * PRIOR_S
        self._sxx = [prior, prior]
        self._sxy = [prior * inertia_kg_m2[0], prior * inertia_kg_m2[1]]
        self._dt_s = -1.0
        self._alpha_tau = 1.0
        self._forget = 1.0
        self._k = 0  # samples since the last one taken

    def set_lag(self, lag_s: float) -> None:
        """A new modelled rotor lag (ADRC_MOTOR_TAU), keeping what was learnt."""
        self._lag_s = max(lag_s, 0.0)
        self._dt_s = -1.0

    def reset(self) -> None:
        """Forget the reference's state (arming), keep what was learnt: J does not change on the ground."""
        self._x = [0.0, 0.0]
        self._k = 0

    def update(self, rate_d_dot_rad_s2: Vec3, dt_s: float) -> bool:
        """Step the regressor x; True when this sample is informative on an axis, and ``learn`` should take it
        (split so the observer's z is read only then: at hover this is all the estimate costs). One sample in
        EVERY is taken: the regressor steps EVERY x dt on it (w_d_dot is piecewise constant: a flip's ramps),
        and ``learn`` weighs it so."""
        k = self._k + 1
        if k < EVERY:
            self._k = k
            return False
        self._k = 0
        dt_s = EVERY * dt_s
        if dt_s != self._dt_s:
            self._dt_s = dt_s
            self._alpha_tau = 1.0 - math.exp(-dt_s / self._lag_s) if self._lag_s > 0.0 else 1.0
            self._forget = math.exp(-dt_s / MEMORY_S)
        x = self._x
        a = self._alpha_tau
        x0 = x[0] = x[0] + a * (rate_d_dot_rad_s2[0] - x[0])
        x1 = x[1] = x[1] + a * (rate_d_dot_rad_s2[1] - x[1])
        return x0 * x0 > X_MIN * X_MIN or x1 * x1 > X_MIN * X_MIN

    def learn(self, z_rad_s2: Vec3) -> Vec3 | None:
        """Take the observer's z for an informative sample; returns the new J^ when it has moved by ``CHANGE``
        since last handed on, else None."""
        dt_s, (x0, x1) = self._dt_s, self._x
        if x0 * x0 > X_MIN * X_MIN:  # unchained compares: CPython 3.11 specialises only those
            self._learn(0, x0, z_rad_s2[0], dt_s)
        if x1 * x1 > X_MIN * X_MIN:
            self._learn(1, x1, z_rad_s2[1], dt_s)
        lo, hi = LIMITS
        j0, g = self.j0, self._given
        jx = min(max(self._sxy[0] / self._sxx[0], lo * j0[0]), hi * j0[0])
        jy = min(max(self._sxy[1] / self._sxx[1], lo * j0[1]), hi * j0[1])
        self.j_hat = (jx, jy, j0[2])
        if abs(jx - g[0]) > CHANGE * g[0] or abs(jy - g[1]) > CHANGE * g[1]:
            self._given = self.j_hat
            return self.j_hat
        return None

    def _learn(self, i: int, x: float, z: float, dt_s: float) -> None:
        y = self._given[i] * (x - z)
        if not math.isfinite(y):
            return
        f = self._forget
        self._sxx[i] = f * self._sxx[i] + x * x * dt_s
        self._sxy[i] = f * self._sxy[i] + y * x * dt_s
