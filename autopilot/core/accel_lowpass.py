"""The accelerometer low-pass the attitude estimator's tilt correction reads (autopilot/core/estimator.py).

The rotors shake the accelerometer at their frequency and the blade pass (tens of m/s^2 at 90-200 Hz, tones
above 250 Hz aliased at 500 Hz). A second-order Butterworth (bilinear, prewarped; PX4's IMU_ACCEL_CUTOFF is
the same kind of filter) at 10 Hz keeps 1 % of a 90 Hz tone and under 0.1 % at 180-200 Hz, thanks to its
double zero at Nyquist, for about the arithmetic of two first-order sections; two cascaded first-order
sections at the same cutoff keep 1.4 % and 0.5 %, and sit 6 dB down at the cutoff. The estimator runs it in
direct form I (inline: no call per axis); the coefficients come from here once per dt.
"""

from __future__ import annotations

import math


def lowpass_coefficients(cutoff_hz: float, dt_s: float) -> tuple[float, float, float]:
    """(b0, a1, a2) of the second-order Butterworth low-pass (b1 = 2 b0, b2 = b0):
    y = b0 (x + 2 x1 + x2) - a1 y1 - a2 y2. A cutoff of 0, or at or above 0.45 of the sample rate, is no
    filter: (1, 0, 0)."""
    if not cutoff_hz > 0.0 or not dt_s > 0.0 or cutoff_hz * dt_s >= 0.45:
        return 1.0, 0.0, 0.0
    k = math.tan(math.pi * cutoff_hz * dt_s)
    r2k = math.sqrt(2.0) * k
    n = 1.0 / (1.0 + r2k + k * k)
    return k * k * n, 2.0 * (k * k - 1.0) * n, (1.0 - r2k + k * k) * n
