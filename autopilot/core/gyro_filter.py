"""The rate controller's gyro filters: PX4's and Betaflight's chain, in plain floats.

Not in the paper, whose IMU is ideal. A real gyro carries each rotor's
vibration at its rotation frequency and the blade-pass multiple, and an
observer with w_o of a few hundred rad/s turns that into a disturbance
estimate of the same size as the motors' torque. Per axis, in this order:

1. a second-order Butterworth low-pass at ``cutoff_hz`` (PX4's
   IMU_GYRO_CUTOFF, ``math::LowPassFilter2p``: bilinear transform, prewarped);
2. an optional static notch (IMU_GYRO_NF0_FRQ, IMU_GYRO_NF0_BW);
3. with rotor speeds reported by the ESCs, on roll and pitch, one notch per rotor per harmonic
   at h x Omega_i / 2 pi (IMU_GYRO_DNF_HMC harmonics, IMU_GYRO_DNF_BW wide,
   none below IMU_GYRO_DNF_MIN: Betaflight's RPM filter, PX4's
   IMU_GYRO_DNF_EN = 1). Only the centre moves, so each update is one cosine
   per rotor (the harmonics by the Chebyshev recurrence) and no other trig.
   A tone above Nyquist reaches a 500 Hz sampled gyro at its alias, and a
   digital notch's coefficients depend on cos(2 pi f / fs) alone, which is
   the same for f and its alias: the notch sits where the tone lands. Yaw
   has the low-pass alone: its rate loop runs at half the roll/pitch
   bandwidth (autopilot/core/motor_model.py, item 3), so the low-pass's
   lag costs it less, and each axis of notches is ~4 % of a control step.

The filters delay what the controller sees. ``torque`` passes the rate
controller's torque through a second copy of the low-pass, so an observer
fed it and the filtered gyro sees one consistent system (J d(F w)/dt =
F tau + F zeta) instead of reading the filter's lag as disturbance;
``delay_s`` is the low-pass's low-frequency group delay, sqrt(2) / (2 pi f_c),
which the observer predicts across (autopilot/core/eso.py). The notches'
phase below their band is left out (a few degrees at the loop's ~10 Hz).

Notch: PX4's ``math::NotchFilter`` (alpha = tan(pi BW / fs), beta =
-cos(2 pi f / fs)): b0 = b2 = 1 / (1 + alpha), b1 = a1 = 2 beta b0,
a2 = (1 - alpha) b0. Every filter runs in direct form I (see ``gyro``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from autopilot.core.frames import Vec3

Quad = tuple[float, float, float, float]
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class GyroFilterConfig:
    cutoff_hz: float  # IMU_GYRO_CUTOFF; 0 = no low-pass
    notch_hz: float  # IMU_GYRO_NF0_FRQ; 0 = no static notch
    notch_bw_hz: float  # IMU_GYRO_NF0_BW
    rpm_harmonics: int  # IMU_GYRO_DNF_HMC; 0 = no rotor-speed notches (IMU_GYRO_DNF_EN 0)
    rpm_bw_hz: float  # IMU_GYRO_DNF_BW
    rpm_min_hz: float  # IMU_GYRO_DNF_MIN: a rotor's notch is off below this (folded) frequency


def lowpass_coefficients(cutoff_hz: float, sample_hz: float) -> tuple[float, float, float, float, float]:
    """(b0, b1, b2, a1, a2) of PX4's LowPassFilter2p; a pass-through at or above Nyquist or for 0 Hz."""
    if not 0.0 < cutoff_hz < 0.5 * sample_hz:
        return (1.0, 0.0, 0.0, 0.0, 0.0)
    fr = sample_hz / cutoff_hz
    ohm = math.tan(math.pi / fr)
    c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
    b0 = ohm * ohm / c
    return (b0, 2.0 * b0, b0, 2.0 * (ohm * ohm - 1.0) / c, (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c)


def lowpass_delay_s(cutoff_hz: float, sample_hz: float) -> float:
    """Group delay at 0 Hz of the low-pass as built for ``sample_hz``: -d(phase)/d(omega) of its response."""
    b0, b1, b2, a1, a2 = lowpass_coefficients(cutoff_hz, sample_hz)
    # For H = B(z)/A(z), the delay at DC in samples is sum(k b_k)/sum(b_k) - sum(k a_k)/sum(a_k).
    nb, db = b1 + 2.0 * b2, b0 + b1 + b2
    na, da = a1 + 2.0 * a2, 1.0 + a1 + a2
    return (nb / db - na / da) / sample_hz


class GyroFilter:
    """The chain for one gyro, and the low-pass's twin for the torque (module docstring)."""

    __slots__ = ("cfg", "_lp", "_g", "_t", "_nf", "_nf_s", "_b0_rpm", "_a2_rpm", "_c_min",
                 "_rpm_s", "_rpm_coef", "delay_s", "_dt_s", "_pending", "_lp_on", "_nf_on", "_cache")

    def __init__(self, cfg: GyroFilterConfig) -> None:
        self.cfg = cfg
        self._dt_s = -1.0
        self._pending: Vec3 | None = None
        self.delay_s = 0.0
        self._lp = self._nf = (1.0, 0.0, 0.0, 0.0, 0.0)
        self._lp_on = self._nf_on = False
        self._b0_rpm = self._a2_rpm = self._c_min = 0.0
        z = (0.0,) * 12  # DF1 state per axis: x[n-1], x[n-2], y[n-1], y[n-2]
        self._g = self._t = self._nf_s = z
        self._cache: dict[float, Any] = {}  # dt -> the coefficients ``retune`` sets
        self._rpm_s: list[tuple[float, ...] | None] = []
        self._rpm_coef: list[tuple[float, bool]] = []
        self.reset()

    def reset(self, gyro_rad_s: Vec3 | None = None) -> None:
        """Zero state; with ``gyro_rad_s``, settled at that rate (and no torque) from the next sample on."""
        self._pending = gyro_rad_s
        self._g = self._t = self._nf_s = (0.0,) * 12
        n = 4 * max(0, self.cfg.rpm_harmonics)
        self._rpm_s = [None] * n  # per notch, DF1: x[n-1], x[n-2], y[n-1], y[n-2], roll and pitch; None: at rest
        self._rpm_coef = [(0.0, False)] * n  # (a1, on): a notch that is off passes the sample through

    def prime(self, gyro_rad_s: Vec3, torque_nm: Vec3) -> None:
        """Start every filter settled at these inputs, as if they had been there for ever (unit DC gain)."""
        x0, x1, x2 = gyro_rad_s
        self._g = self._nf_s = (x0, x0, x0, x0, x1, x1, x1, x1, x2, x2, x2, x2)
        t0, t1, t2 = torque_nm
        self._t = (t0, t0, t0, t0, t1, t1, t1, t1, t2, t2, t2, t2)
        self._rpm_s = [None] * len(self._rpm_s)  # at rest at the next sample

    def retune(self, dt_s: float) -> None:
        """Coefficients for ``dt_s``, cached: a lossy link alternates between one and two sample periods."""
        hit = self._cache.get(dt_s)
        if hit is not None:
            (self._lp, self._lp_on, self.delay_s, self._nf, self._nf_on, self._b0_rpm, self._a2_rpm,
             self._c_min) = hit
            self._dt_s = dt_s
            return
        fs = 1.0 / dt_s
        c = self.cfg
        self._lp = lowpass_coefficients(c.cutoff_hz, fs)
        self._lp_on = self._lp != (1.0, 0.0, 0.0, 0.0, 0.0)
        self.delay_s = lowpass_delay_s(c.cutoff_hz, fs)
        if c.notch_hz > 0.0 and c.notch_hz < 0.5 * fs:
            alpha = math.tan(math.pi * c.notch_bw_hz / fs)
            b0 = 1.0 / (1.0 + alpha)
            b1 = -2.0 * math.cos(TWO_PI * c.notch_hz / fs) * b0
            self._nf = (b0, b1, b0, b1, (1.0 - alpha) * b0)
        else:
            self._nf = (1.0, 0.0, 0.0, 0.0, 0.0)
        self._nf_on = self._nf != (1.0, 0.0, 0.0, 0.0, 0.0)
        alpha = math.tan(math.pi * min(c.rpm_bw_hz, 0.45 * fs) / fs)
        self._b0_rpm = 1.0 / (1.0 + alpha)
        self._a2_rpm = (1.0 - alpha) * self._b0_rpm
        self._c_min = math.cos(TWO_PI * min(c.rpm_min_hz, 0.5 * fs) / fs)
        self._dt_s = dt_s
        if len(self._cache) >= 16:
            self._cache.clear()  # dt all over the place: bounded memory, recompute
        self._cache[dt_s] = (self._lp, self._lp_on, self.delay_s, self._nf, self._nf_on, self._b0_rpm,
                             self._a2_rpm, self._c_min)

    @property
    def lowpass(self) -> tuple[float, float, float, float, float]:
        """The low-pass's (b0, b1, b2, a1, a2) at the last dt (a pass-through before the first sample)."""
        return self._lp

    def set_rotor_speeds(self, speed_rad_s: Quad) -> None:
        """Move the rotor notches to the reported speeds (one cosine per rotor). The flight core calls it every
        other report: a rotor at its torque limit moves ~2.5 Hz in a 2 ms step, a sixth of the notch's width."""
        hm = self.cfg.rpm_harmonics
        if hm <= 0 or self._dt_s <= 0.0:  # (no sample filtered yet: no rate to place them at)
            return
        coef = self._rpm_coef
        c_min = self._c_min
        k = self._dt_s  # a rotor at Omega rad/s turns Omega dt rad per sample: 2 pi f / fs
        if hm == 1:  # the fundamental only (the default): four cosines, no recurrence
            cos = math.cos
            w1, w2, w3, w4 = speed_rad_s
            c1, c2, c3, c4 = cos(w1 * k), cos(w2 * k), cos(w3 * k), cos(w4 * k)
            # (a stopped rotor has cos 1, above cos(2 pi f_min / fs): off like any slow one)
            b = -2.0 * self._b0_rpm
            coef[0] = (b * c1, c1 < c_min)
            coef[1] = (b * c2, c2 < c_min)
            coef[2] = (b * c3, c3 < c_min)
            coef[3] = (b * c4, c4 < c_min)
            return
        j = 0
        for w in speed_rad_s:
            c1 = math.cos(w * k) if w > 0.0 else 1.0
            cp, c = 1.0, c1
            for _ in range(hm):
                # Off below the least frequency (folded: cos is above cos(2 pi f_min / fs)).
                coef[j] = (-2.0 * self._b0_rpm * c, c < c_min)
                j += 1
                cp, c = c, 2.0 * c1 * c - cp
        return

    def gyro(self, gyro_rad_s: Vec3, dt_s: float, bias_rad_s: Vec3 = (0.0, 0.0, 0.0)) -> Vec3:
        """One filtered gyro sample, ``bias_rad_s`` (the estimator's) taken off first."""
        if dt_s != self._dt_s:
            self.retune(dt_s)
        if self._pending is not None:
            self.prime(self._pending, (0.0, 0.0, 0.0))
            self._pending = None
        g0, g1, g2 = gyro_rad_s
        b0, b1, b2 = bias_rad_s
        y0 = x0 = g0 - b0
        y1 = x1 = g1 - b1
        y2 = x2 = g2 - b2
        # Direct form I, state (x[n-1], x[n-2], y[n-1], y[n-2]) per axis: new coefficients (dt changed) act on
        # past samples, where the transposed form's state would jump by their products.
        if self._lp_on:
            b0, _, _, a1, a2 = self._lp  # b1 = 2 b0, b2 = b0
            p0, q0, r0, t0, p1, q1, r1, t1, p2, q2, r2, t2 = self._g
            y0 = b0 * (x0 + p0 + p0 + q0) - a1 * r0 - a2 * t0
            y1 = b0 * (x1 + p1 + p1 + q1) - a1 * r1 - a2 * t1
            y2 = b0 * (x2 + p2 + p2 + q2) - a1 * r2 - a2 * t2
            self._g = (x0, p0, y0, r0, x1, p1, y1, r1, x2, p2, y2, r2)
        if self._nf_on:
            b0, a1, _, _, a2 = self._nf  # b2 = b0, a1 = b1
            x0, x1, x2 = y0, y1, y2
            p0, q0, r0, t0, p1, q1, r1, t1, p2, q2, r2, t2 = self._nf_s
            y0 = b0 * (x0 + q0) + a1 * (p0 - r0) - a2 * t0
            y1 = b0 * (x1 + q1) + a1 * (p1 - r1) - a2 * t1
            y2 = b0 * (x2 + q2) + a1 * (p2 - r2) - a2 * t2
            self._nf_s = (x0, p0, y0, r0, x1, p1, y1, r1, x2, p2, y2, r2)
        coef = self._rpm_coef
        if coef:
            # Direct form I (state: the last two inputs and outputs): a notch that moves every step rings
            # far less in it than in the transposed form II, which carries the old coefficients' products
            # (Betaflight's RPM filter runs biquadFilterApplyDF1 for the same reason). One state tuple per
            # notch, unpacked and packed once: indexing a flat list per value cost twice the arithmetic.
            b0, a2 = self._b0_rpm, self._a2_rpm
            st = self._rpm_s
            # A notch that is off passes the sample and forgets its state (None): turned on again it starts
            # at rest at the signal of then, not from the one it was left with.
            if len(coef) == 4:  # the fundamental only (the default), written out: no loop, no indexing
                c1, c2, c3, c4 = coef
                s1, s2, s3, s4 = st
                a1, on = c1
                if on:
                    p0, q0, r0, t0, p1, q1, r1, t1 = s1 if s1 is not None else (y0, y0, y0, y0, y1, y1, y1, y1)
                    z0 = b0 * (y0 + q0) + a1 * (p0 - r0) - a2 * t0
                    z1 = b0 * (y1 + q1) + a1 * (p1 - r1) - a2 * t1
                    s1 = (y0, p0, z0, r0, y1, p1, z1, r1)
                    y0, y1 = z0, z1
                else:
                    s1 = None
                a1, on = c2
                if on:
                    p0, q0, r0, t0, p1, q1, r1, t1 = s2 if s2 is not None else (y0, y0, y0, y0, y1, y1, y1, y1)
                    z0 = b0 * (y0 + q0) + a1 * (p0 - r0) - a2 * t0
                    z1 = b0 * (y1 + q1) + a1 * (p1 - r1) - a2 * t1
                    s2 = (y0, p0, z0, r0, y1, p1, z1, r1)
                    y0, y1 = z0, z1
                else:
                    s2 = None
                a1, on = c3
                if on:
                    p0, q0, r0, t0, p1, q1, r1, t1 = s3 if s3 is not None else (y0, y0, y0, y0, y1, y1, y1, y1)
                    z0 = b0 * (y0 + q0) + a1 * (p0 - r0) - a2 * t0
                    z1 = b0 * (y1 + q1) + a1 * (p1 - r1) - a2 * t1
                    s3 = (y0, p0, z0, r0, y1, p1, z1, r1)
                    y0, y1 = z0, z1
                else:
                    s3 = None
                a1, on = c4
                if on:
                    p0, q0, r0, t0, p1, q1, r1, t1 = s4 if s4 is not None else (y0, y0, y0, y0, y1, y1, y1, y1)
                    z0 = b0 * (y0 + q0) + a1 * (p0 - r0) - a2 * t0
                    z1 = b0 * (y1 + q1) + a1 * (p1 - r1) - a2 * t1
                    s4 = (y0, p0, z0, r0, y1, p1, z1, r1)
                    y0, y1 = z0, z1
                else:
                    s4 = None
                self._rpm_s = [s1, s2, s3, s4]
                return (y0, y1, y2)
            for j in range(len(coef)):
                a1, on = coef[j]  # a1 = b1 = 2 beta b0 = -2 cos(2 pi f / fs) b0
                if on:
                    sj = st[j]
                    p0, q0, r0, t0, p1, q1, r1, t1 = sj if sj is not None else (y0, y0, y0, y0, y1, y1, y1, y1)
                    z0 = b0 * (y0 + q0) + a1 * (p0 - r0) - a2 * t0
                    z1 = b0 * (y1 + q1) + a1 * (p1 - r1) - a2 * t1
                    st[j] = (y0, p0, z0, r0, y1, p1, z1, r1)
                    y0, y1 = z0, z1
                else:
                    st[j] = None
        return (y0, y1, y2)

    def torque(self, torque_nm: Vec3) -> Vec3:
        """The low-pass's twin: the torque as the filtered gyro will see its effect (after ``gyro``)."""
        if not self._lp_on:
            return torque_nm
        b0, _, _, a1, a2 = self._lp
        x0, x1, x2 = torque_nm
        p0, q0, r0, t0, p1, q1, r1, t1, p2, q2, r2, t2 = self._t
        y0 = b0 * (x0 + p0 + p0 + q0) - a1 * r0 - a2 * t0
        y1 = b0 * (x1 + p1 + p1 + q1) - a1 * r1 - a2 * t1
        y2 = b0 * (x2 + p2 + p2 + q2) - a1 * r2 - a2 * t2
        self._t = (x0, p0, y0, r0, x1, p1, y1, r1, x2, p2, y2, r2)
        return (y0, y1, y2)
