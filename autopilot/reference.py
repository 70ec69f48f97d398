"""Reference generator: q_d(t) integrated from w_d(t) ("Attitude Model Kinematic", eqs 4 and 7).

Two ways in, one state out (q_d, w_d, w_d_dot):
- ``rate_step``: the paper's path. w_d comes from sticks, an offboard stream
  or the flip trajectory and q_d <- q_d (x) exp(1/2 w_d dt), the exact
  exponential map, so a 720 deg flip ends where the integral of w_d says.
- ``attitude_step``: for level recovery and attitude modes. A target
  attitude is turned into a bounded w_d (P on the error between q_d and the
  target, rate-limited), and q_d is then integrated from that w_d exactly as
  above, so the law always sees a consistent (q_d, w_d, w_d_dot) triple.

``anchor`` re-anchors q_d to the measured attitude (mode entry, arming,
after a failsafe), as paper-notes prescribes.
"""

from __future__ import annotations

import math

from autopilot.frames import QUAT_IDENTITY, Quat, Vec3, ZERO3, is_finite3, q_conj, q_integrate, q_mul, q_normalize


class ReferenceGenerator:
    __slots__ = ("q_d", "rate_d_rad_s", "rate_d_dot_rad_s2")

    def __init__(self) -> None:
        self.q_d: Quat = QUAT_IDENTITY
        self.rate_d_rad_s: Vec3 = ZERO3
        self.rate_d_dot_rad_s2: Vec3 = ZERO3

    def anchor(self, q: Quat) -> None:
        self.q_d = q_normalize(q)
        self.rate_d_rad_s = ZERO3
        self.rate_d_dot_rad_s2 = ZERO3

    def rate_step(self, rate_d_rad_s: Vec3, rate_d_dot_rad_s2: Vec3 | None, dt_s: float) -> None:
        """Advance q_d over the dt_s just elapsed to this sample, then take its w_d.

        q_d is integrated with the mean of the previous and the new w_d
        (trapezoid, then the exact exponential map), so for a piecewise-linear
        w_d such as eq 14 q_d(t_k) is the exact integral at the sample and the
        law sees q_d(t_k) together with w_d(t_k). With a left-held w_d instead,
        q_d runs ahead on a falling ramp by w_dot dt^2 / 2 a step (~1.5 deg
        over a flip's 0.2 s ramp at 500 Hz), which the attitude term then
        fights. w_d_dot is given, or differenced from w_d when None.
        """
        if not is_finite3(rate_d_rad_s):
            rate_d_rad_s = ZERO3
        if rate_d_dot_rad_s2 is None or not is_finite3(rate_d_dot_rad_s2):
            prev = self.rate_d_rad_s
            inv = 1.0 / dt_s
            rate_d_dot_rad_s2 = ((rate_d_rad_s[0] - prev[0]) * inv,
                                 (rate_d_rad_s[1] - prev[1]) * inv,
                                 (rate_d_rad_s[2] - prev[2]) * inv)
        prev = self.rate_d_rad_s
        mean = (0.5 * (prev[0] + rate_d_rad_s[0]), 0.5 * (prev[1] + rate_d_rad_s[1]),
                0.5 * (prev[2] + rate_d_rad_s[2]))
        self.q_d = q_integrate(self.q_d, mean, dt_s)
        self.rate_d_rad_s = rate_d_rad_s
        self.rate_d_dot_rad_s2 = rate_d_dot_rad_s2

    def attitude_step(self, q_target: Quat, gain_1_s: Vec3, rate_max_rad_s: Vec3, dt_s: float) -> None:
        """Steer q_d towards q_target with a bounded rate, then integrate as in rate_step."""
        e = q_mul(q_conj(self.q_d), q_normalize(q_target))
        k = 2.0 if e[0] >= 0.0 else -2.0
        # 2 sign(e0) e_v ~ rotation vector of the error for small angles, bounded for large.
        gx, gy, gz = gain_1_s
        mx, my, mz = rate_max_rad_s
        wx, wy, wz = k * e[1] * gx, k * e[2] * gy, k * e[3] * gz
        wx = mx if wx > mx else (-mx if wx < -mx else wx)
        wy = my if wy > my else (-my if wy < -my else wy)
        wz = mz if wz > mz else (-mz if wz < -mz else wz)
        self.rate_step((wx, wy, wz), None, dt_s)


def rate_from_sticks(stick: float, rate_max_rad_s: float, expo: float) -> float:
    """PX4's superexpo-free ACRO curve: (1 - e) x + e x^3, scaled to the rate limit."""
    x = max(-1.0, min(1.0, stick)) if math.isfinite(stick) else 0.0
    e = max(0.0, min(1.0, expo))
    return rate_max_rad_s * ((1.0 - e) * x + e * x * x * x)
