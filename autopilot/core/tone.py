"""Tone tracker: finds a periodic disturbance in the ESO's zeta^ so the observer can model it.

Paper eq 12's disturbance, 1.5 cos 50t sin 5t sin 0.2t, is an 8 Hz tone. Behind 25 ms rotors and the
gyro filter, cancelling zeta^ as estimated arrives about 60 deg late at 8 Hz, where a late cancellation
adds as much error as it removes and the loop's sensitivity peaks (docs/method.md, "A periodic
disturbance"). A tone, unlike broadband disturbance, can be predicted: once its frequency is known the
observer carries it as an internal model (autopilot/core/eso.py, the harmonic state) and the law cancels
it where it will be when the rotors answer.

Roll and pitch, the flip's axes, each on its zeta^/J (rad/s^2); yaw is not tracked (its torque is the rotors'
drag, too slow to lead a tone with, and the tracker costs a tenth of a control step per axis):
- a band-pass biquad over ADRC_TONE_FMIN..ADRC_TONE_FMAX removes the slow part (gravity offsets, the
  flip's gyroscopic term) and the rotor-synchronous vibration above;
- a two-tap linear-prediction fit with exponential forgetting gives the frequency: any sinusoid obeys
  y[n] + y[n-2] = 2 cos(w dt) y[n-1], whatever its amplitude and phase, so c = sum y1 (y0 + y2) /
  (2 sum y1^2) and w = acos(c) / dt (an amplitude-modulated tone such as eq 12's keeps its carrier);
- the tone is locked while its band-passed RMS is at least ADRC_TONE_AMIN, over the fit's memory and now
  (the envelope y1^2 + ((y0 - y2) / (2 sin(w dt)))^2, a sinusoid's amplitude^2 at once), and its
  frequency holds within LOCK_SPREAD of its mean, and the two-tap model explains the band-passed signal:
  the part of y0 + y2 that 2 c y1 leaves, 1 - corr(y1, y0 + y2)^2, is at most FIT_RESIDUAL_MAX (a sinusoid
  leaves none; eq 12's modulated tone 0.006, 0.05 under 30 rad/s^2 of white noise; the noise alone leaves
  0.1-0.7, yet fits a steady frequency: at the block rate its band-passed centroid lies inside the band,
  where at 250 Hz it lay above). A flip's transient has
  energy in the band too, but its frequency wanders while it lasts, and once it has passed the fit's
  memory still holds a steady frequency but nothing is there now. A disturbance that repeats holds still.
  Unlocking needs half the amplitude over the memory, twice the spread, or QUIET_S below half the
  amplitude now (eq 12's envelope passes through zero every 0.63 s), so the observer does not toggle.

The tracker runs on blocks of BLOCK samples (their mean, once per block): at 500 Hz a 12 Hz tone is 5 such
samples a period, the block mean passes it at 0.94 and has its first null at 62.5 Hz, so what the observer
leaves of the gyro's vibration does not fold into the band; the tracker then costs an eighth of running it on
every sample. The frequency is all it gives, so the block's delay (3.5 samples) costs nothing. The output is
per axis the tone's frequency, rounded to ROUND_RAD_S (the observer caches its gains per frequency), or 0 with
no tone locked. Pure: no I/O, dt from the caller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

FORGET_S = 0.15  # the fit's memory: a dozen periods of an 8 Hz tone
SPREAD_S = 0.1  # the lock statistics' memory
LOCK_SPREAD = 0.05  # mean absolute deviation of the frequency, relative, to lock (twice this unlocks)
QUIET_S = 0.15  # a locked tone held through this long a lull
ROUND_RAD_S = 1.0  # frequency resolution handed to the observer (its gain cache key)
BLOCK = 8  # samples per tracker step (module docstring)
FIT_RESIDUAL_MAX = 0.05  # 1 - corr(y1, y0 + y2)^2 to lock (twice this holds); module docstring


@dataclass(frozen=True, slots=True)
class ToneConfig:
    enabled: bool  # ADRC_TONE_EN
    f_min_hz: float  # ADRC_TONE_FMIN: lowest tone tracked (and the band-pass's lower edge)
    f_max_hz: float  # ADRC_TONE_FMAX: highest tone tracked (and the band-pass's upper edge)
    amp_min_rad_s2: float  # ADRC_TONE_AMIN: band-passed RMS of zeta^/J needed to lock


class _Axis:
    __slots__ = ("x1", "x2", "y1", "y2", "sxy", "sxx", "syy", "spp", "env2", "quiet_s", "w_mean", "w_dev", "locked")

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        self.x1 = self.x2 = self.y1 = self.y2 = 0.0
        self.sxy = self.sxx = self.syy = self.spp = self.env2 = self.quiet_s = 0.0
        self.w_mean = self.w_dev = 0.0
        self.locked = False


class ToneTracker:
    """Independent trackers for roll and pitch; ``update`` returns the tones in rad/s (0: none; yaw always 0)."""

    __slots__ = ("cfg", "_axes", "_dt_s", "_bp", "_a", "_a_dev", "_w_lo", "_w_hi", "tones_rad_s", "_n", "_sx", "_sy")

    def __init__(self, cfg: ToneConfig) -> None:
        self.cfg = cfg
        self._axes = (_Axis(), _Axis())
        self._dt_s = -1.0
        self._bp = (0.0, 0.0, 0.0, 0.0)
        self._a = self._a_dev = 0.0
        self._w_lo = self._w_hi = 0.0
        self.tones_rad_s = (0.0, 0.0, 0.0)
        self._n = 0  # samples in the block so far, and their sums of zeta^/J (roll, pitch)
        self._sx = self._sy = 0.0

    def reset(self) -> None:
        self._axes = (_Axis(), _Axis())
        self.tones_rad_s = (0.0, 0.0, 0.0)
        self._n = 0
        self._sx = self._sy = 0.0

    def _retune(self, dt_s: float) -> None:
        c = self.cfg
        nyq = 0.45 / dt_s
        lo, hi = min(c.f_min_hz, nyq), min(c.f_max_hz, nyq)
        f0 = math.sqrt(max(lo, 1e-3) * max(hi, 1e-3))
        q = f0 / max(hi - lo, 1e-3)
        w0 = 2.0 * math.pi * f0 * dt_s
        alpha = math.sin(w0) / (2.0 * q)
        a0 = 1.0 + alpha
        # RBJ band-pass (0 dB at f0): b = (alpha, 0, -alpha) / a0, a = (1, -2 cos w0, 1 - alpha) / a0.
        self._bp = (alpha / a0, -2.0 * math.cos(w0) / a0, (1.0 - alpha) / a0, 0.0)
        self._a = min(1.0, dt_s / FORGET_S)
        self._a_dev = min(1.0, dt_s / SPREAD_S)
        self._w_lo, self._w_hi = 2.0 * math.pi * lo, 2.0 * math.pi * hi
        self._dt_s = dt_s

    def update(self, zeta_nm: tuple[float, float, float], inertia_kg_m2: tuple[float, float, float],
               dt_s: float) -> tuple[float, float, float]:
        """One sample of zeta^ (N m) on an inertia J (kg m^2) per axis; returns the locked tones (rad/s, 0: none),
        the same tuple until they change. Fed in N m, as the observer keeps it, and divided by J once a block."""
        n = self._n + 1
        sx = self._sx + zeta_nm[0]
        sy = self._sy + zeta_nm[1]
        if n < BLOCK:
            self._n, self._sx, self._sy = n, sx, sy
            return self.tones_rad_s
        self._n = 0
        self._sx = self._sy = 0.0
        if not self.cfg.enabled or dt_s <= 0.0:
            return self.tones_rad_s
        mean = (sx / (BLOCK * inertia_kg_m2[0]), sy / (BLOCK * inertia_kg_m2[1]))
        dt_s = BLOCK * dt_s  # the block's period
        if abs(dt_s - self._dt_s) > 1e-12:
            self._retune(dt_s)
        b0, a1, a2, _ = self._bp
        a, a_dev = self._a, self._a_dev
        amin2 = self.cfg.amp_min_rad_s2 ** 2
        out = [0.0, 0.0]
        for i, s in enumerate(self._axes):
            x = mean[i]
            if not math.isfinite(x):
                s.clear()  # this axis starts over; the others keep their tones
                continue
            y = b0 * (x - s.x2) - a1 * s.y1 - a2 * s.y2
            s.x2, s.x1 = s.x1, x
            y1, y2 = s.y1, s.y2
            s.y2, s.y1 = y1, y
            s.sxy += a * (y1 * (y + y2) - s.sxy)
            s.sxx += a * (y1 * y1 - s.sxx)
            s.syy += a * (y * y - s.syy)
            p = y + y2
            s.spp += a * (p * p - s.spp)
            if s.sxx <= 0.0 or s.spp <= 0.0:
                continue
            c = s.sxy / (2.0 * s.sxx)
            w = math.acos(1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)) / dt_s
            if s.w_mean == 0.0:  # first estimate: the spread starts at 100 %, so a lock takes ~0.3 s
                s.w_mean = s.w_dev = w
            s.w_mean += a_dev * (w - s.w_mean)
            s.w_dev += a_dev * (abs(w - s.w_mean) - s.w_dev)
            wm = s.w_mean
            inside = self._w_lo <= wm <= self._w_hi
            was = s.locked
            # What the two-tap model leaves unexplained, as a fraction: 1 - corr(y1, y0 + y2)^2.
            residual = 1.0 - s.sxy * s.sxy / (s.sxx * s.spp)
            if not (inside and residual <= (2.0 if was else 1.0) * FIT_RESIDUAL_MAX
                    and s.syy >= (0.25 if was else 1.0) * amin2
                    and s.w_dev <= (2.0 if was else 1.0) * LOCK_SPREAD * wm):
                s.locked = False
                continue
            # Amplitude^2 now, against RMS^2: a sinusoid's is twice. Only a lock, or one about to be, needs it.
            sq = 2.0 * math.sin(wm * dt_s)
            env2 = y1 * y1 + ((y - y2) / sq) ** 2 if sq > 1e-6 else 0.0
            if was:
                s.quiet_s = 0.0 if env2 >= 0.5 * amin2 else s.quiet_s + dt_s
                s.locked = s.quiet_s < QUIET_S
            else:
                s.locked, s.quiet_s = env2 >= 2.0 * amin2, 0.0
            if s.locked:
                out[i] = ROUND_RAD_S * round(wm / ROUND_RAD_S)
        t = self.tones_rad_s
        if out[0] != t[0] or out[1] != t[1]:
            self.tones_rad_s = (out[0], out[1], 0.0)
        return self.tones_rad_s
