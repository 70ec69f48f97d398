"""The IMU chip's low-pass filter, stepped one output sample (``n`` internal samples) at a time.

What it models: an ICM-42688-class chip samples its ADC fast, low-passes
the stream in hardware and hands out every ``n``-th filtered value. The
ICM-42688-P's chain is ADC -> anti-alias filter (second order, 42-3979 Hz;
datasheet DS-000347 v1.7 sec. 5.3) -> UI filter -> output data rate;
Betaflight runs it at an 8 kHz output rate with the AAF at 258 Hz and the
UI filter in its low-latency setting (src/main/drivers/accgyro/
accgyro_spi_icm426xx.c). Here the chain is one second-order Butterworth
low-pass at ``cutoff_hz``, discretised at the internal rate ``rate_hz`` by
the bilinear transform with the cutoff pre-warped, so its gain has a closed
form a test can work by hand:

    K = tan(pi fc / fs),  |H(f)| = 1 / sqrt(1 + (tan(pi f / fs) / K)^4)

(unity at DC, 1/sqrt(2) at fc, zero at fs/2), and its complex response at
theta = 2 pi f / fs radians per internal sample is that of the analog
prototype 1 / (1 - w^2 + j sqrt(2) w) at w = tan(theta / 2) / K.

Two ways through it, both exact for what they are given:

- ``run``: the slowly varying rigid-body truth (rate, specific force). The
  plant knows it only at output samples, so between two samples it is taken
  as a straight line; n biquad steps of a ramp are linear in (state, start,
  slope), so ``run`` applies matrices precomputed once: ~20 flops per axis
  per output sample whatever n is.
- ``gain``: a tone (the rotor vibration, sitl/plant/vibration.py) is taken
  through the filter in steady state at its current frequency, and read at
  the output instant; reading the chip's n-times-faster stream every n-th
  sample is exactly what folds a tone above the output Nyquist frequency
  onto its alias. The filter's transient when a rotor changes speed is not
  modelled: rotor speeds change over tens of ms (the motor lag), the
  filter settles within ~1 ms at 258 Hz.
"""

from __future__ import annotations

import math

SQRT2 = math.sqrt(2.0)
# Six axes as three complex lanes (gyro x + j y, accel x + j y, gyro z + j accel z): the filter's
# coefficients are real, so one complex operation filters two axes (half the interpreted arithmetic).
Lanes = tuple[complex, complex, complex]


class ChipLowPass:
    """A second-order Butterworth low-pass at ``cutoff_hz`` running at ``rate_hz``, read every ``n``-th
    sample: independent axes (as ``Lanes``) through ``run``, tones through ``gain``."""

    __slots__ = ("cutoff_hz", "rate_hz", "n", "k", "b0", "a1", "a2", "coef", "state")

    def __init__(self, cutoff_hz: float, rate_hz: float, n: int) -> None:
        if not 0.0 < cutoff_hz < 0.5 * rate_hz:
            raise ValueError(f"imu.lpf_hz {cutoff_hz:g} must be above 0 and below half the rate it runs at "
                             f"({rate_hz:g} Hz: imu.internal_rate_hz, or the output rate)")
        if n < 1:
            raise ValueError(f"a filter read every {n} samples")
        self.cutoff_hz, self.rate_hz, self.n = float(cutoff_hz), float(rate_hz), int(n)
        k = math.tan(math.pi * cutoff_hz / rate_hz)
        norm = 1.0 / (1.0 + SQRT2 * k + k * k)
        b0 = k * k * norm
        b1, b2 = 2.0 * b0, b0
        a1 = 2.0 * (k * k - 1.0) * norm
        a2 = (1.0 - SQRT2 * k + k * k) * norm
        self.k, self.b0, self.a1, self.a2 = k, b0, a1, a2
        # Transposed direct form II as a state space: y = s1 + b0 u; s <- A s + c u,
        # A = [[-a1, 1], [-a2, 0]], c = (b1 - a1 b0, b2 - a2 b0).
        c0, c1 = b1 - a1 * b0, b2 - a2 * b0
        # Over one output step the inputs are u_j = u_p + (u_c - u_p) j / n, j = 1..n. The state before the
        # last input is s_(n-1) = M s_0 + P u_p + Q (u_c - u_p), M = A^(n-1), P = sum_j A^(n-1-j) c,
        # Q = sum_j A^(n-1-j) c j/n (j = 1..n-1); then y = s1_(n-1) + b0 u_c and s_n = A s_(n-1) + c u_c.
        m00, m01, m10, m11 = 1.0, 0.0, 0.0, 1.0
        p0 = p1 = q0 = q1 = 0.0
        for j in range(1, n):
            f = j / n
            m00, m01, m10, m11 = -a1 * m00 + m10, -a1 * m01 + m11, -a2 * m00, -a2 * m01
            p0, p1 = -a1 * p0 + p1 + c0, -a2 * p0 + c1
            q0, q1 = -a1 * q0 + q1 + c0 * f, -a2 * q0 + c1 * f
        e0, e1 = p0 - q0, p1 - q1  # the weights of u_p once (u_c - u_p) is split
        # (y, s1', s2') each = (.. s1) + (.. s2) + (.. u_p) + (.. u_c)
        self.coef = (m00, m01, e0, q0 + b0,
                     m10 - a1 * m00, m11 - a1 * m01, e1 - a1 * e0, q1 - a1 * q0 + c0,
                     -a2 * m00, -a2 * m01, -a2 * e0, c1 - a2 * q0)
        self.state = [0j] * 6  # (s1, s2) per lane

    def settle(self, u: Lanes) -> None:
        """The filter at rest on the constant input ``u`` (unity DC gain): a chip that has been running."""
        st = self.state
        for i in range(3):
            st[2 * i] = (1.0 - self.b0) * u[i]  # y = u = s1 + b0 u
            st[2 * i + 1] = (self.b0 - self.a2) * u[i]  # s2 = b2 u - a2 y, and b2 = b0

    def run(self, prev: Lanes, cur: Lanes) -> Lanes:
        """The output at the sample of ``cur``, the input a straight line from ``prev`` over the n steps."""
        st = self.state
        ys1, ys2, yp, yc, as1, as2, ap, ac, bs1, bs2, bp, bc = self.coef
        g1, g2, a1, a2, z1, z2 = st
        gp, ap_, zp = prev
        gc, ac_, zc = cur
        st[0] = as1 * g1 + as2 * g2 + ap * gp + ac * gc
        st[1] = bs1 * g1 + bs2 * g2 + bp * gp + bc * gc
        st[2] = as1 * a1 + as2 * a2 + ap * ap_ + ac * ac_
        st[3] = bs1 * a1 + bs2 * a2 + bp * ap_ + bc * ac_
        st[4] = as1 * z1 + as2 * z2 + ap * zp + ac * zc
        st[5] = bs1 * z1 + bs2 * z2 + bp * zp + bc * zc
        return (ys1 * g1 + ys2 * g2 + yp * gp + yc * gc, ys1 * a1 + ys2 * a2 + yp * ap_ + yc * ac_,
                ys1 * z1 + ys2 * z2 + yp * zp + yc * zc)

    def gain(self, theta: float) -> complex:
        """The response to a tone of ``theta`` radians per internal sample (2 pi f / rate_hz)."""
        w = math.tan(0.5 * theta) / self.k
        return 1.0 / complex(1.0 - w * w, SQRT2 * w)
