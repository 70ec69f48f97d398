"""Rotor-synchronous vibration as the IMU feels it: two tones per rotor, amplitude proportional to Omega^2.

Each rotor i turns through its phase phi_i, which integrates its speed
(trapezoid over the step between two samples), so a flip's changing rotor
speeds move the tones. Per rotor, with r_i = Omega_i / Omega_hover
(sitl/plant/rotors.py ``hover_rotor_speed_rad_s``), A and G the spec's
accelerometer and gyro amplitudes at hover, rho its blade-pass ratio, B
its blade count and b_i the rotor's imbalance factor:

- the rotor tone, at Omega_i / 2 pi: the centrifugal force of the rotor's
  unbalanced mass, rotating with it in the rotor plane. The accelerometer
  feels it there, A b_i r_i^2 (cos phi_i, sigma_i sin phi_i, 0); acting
  above the centre of mass it rocks the frame about the in-plane axis
  across it, so the gyro reads G b_i r_i^2 (sigma_i sin phi_i, -cos phi_i, 0).
  sigma_i = -s_i is the sense the rotor turns in, seen in body x-y (a CCW
  rotor, s_i = +1, turns from x towards -y).
- the blade-pass tone, at B Omega_i / 2 pi: each blade passing the arm
  pulses the thrust along the rotor axis, so the accelerometer reads
  rho A r_i^2 (0, 0, cos B phi_i), and the pulse at the arm's end rocks the
  frame about the in-plane axis across the arm: rho G r_i^2 (y_i, -x_i, 0)
  / |r| cos B phi_i. Aerodynamic, so the imbalance does not scale it.

The imbalance factors b_i are uniform in 1 +- ``imbalance_spread`` and the
starting phases uniform in [0, 2 pi), drawn in the order (b_1, phi_1, ...,
b_4, phi_4) from the random stream the caller hands in (its own, so the
sensor noise's stream is untouched). A stopped rotor does not vibrate.

With a chip filter (sitl/plant/imu_filter.py) each tone is scaled and
shifted by the filter's response at its frequency and read at the sample
instant, which is where the decimation folds it.
"""

from __future__ import annotations

import math
import random

from autopilot.core.vehicle import ImuSpec
from sitl.plant.imu_filter import SQRT2, ChipLowPass, Lanes
from sitl.plant.rotors import hover_rotor_speed_rad_s
from sitl.plant.state import PlantModel, Vec4

TWO_PI = 2.0 * math.pi


class RotorVibration:
    """The four rotors' phases and imbalance, and the vibration they add to the chip's input."""

    __slots__ = ("accel", "gyro", "ratio", "blades", "inv_hover2", "imbalance", "rotors", "phase", "speeds")

    def __init__(self, spec: ImuSpec, model: PlantModel, rng: random.Random) -> None:
        self.accel, self.gyro = float(spec.vibration_accel_m_s2), float(spec.vibration_gyro_rad_s)
        self.ratio, self.blades = float(spec.blade_pass_ratio), int(spec.blades)
        hover = hover_rotor_speed_rad_s(model)
        self.inv_hover2 = 1.0 / (hover * hover)
        imbalance, phase = [], []
        for _ in range(4):
            imbalance.append(1.0 + spec.imbalance_spread * (2.0 * rng.random() - 1.0))
            phase.append(TWO_PI * rng.random())
        self.imbalance: tuple[float, ...] = tuple(imbalance)
        self.phase = phase
        arms = []
        for x, y in zip(model.rx, model.ry):
            r = math.hypot(x, y)
            arms.append((y / r, -x / r) if r > 0.0 else (0.0, 0.0))  # across the arm, in body x-y
        # Per rotor: imbalance, the sense sigma = -s it turns in (seen in body x-y), the across-arm axis.
        self.rotors = tuple((b, -1.0 if s > 0 else 1.0, ax, ay)
                            for b, s, (ax, ay) in zip(imbalance, model.s, arms))
        self.speeds: Vec4 | None = None  # at the previous sample

    def advance(self, speeds: Vec4, dt_s: float) -> None:
        """Turn each rotor through the angle it covers over ``dt_s`` (its speed linear from the last sample)."""
        prev = self.speeds if self.speeds is not None else speeds
        ph, h = self.phase, 0.5 * dt_s
        ph[0] = (ph[0] + h * (prev[0] + speeds[0])) % TWO_PI
        ph[1] = (ph[1] + h * (prev[1] + speeds[1])) % TWO_PI
        ph[2] = (ph[2] + h * (prev[2] + speeds[2])) % TWO_PI
        ph[3] = (ph[3] + h * (prev[3] + speeds[3])) % TWO_PI
        self.speeds = speeds

    def add(self, lanes: Lanes, speeds: Vec4, lpf: ChipLowPass | None, h_s: float) -> Lanes:
        """``lanes`` (gyro x + j y, accel x + j y, gyro z + j accel z) plus the tones at the current phases;
        through ``lpf`` (its samples ``h_s`` apart) if there is one.

        In body x + j y the rotor tone on the accelerometer is b r^2 e^(j sigma phi), filtered
        H e^(j phi) or its conjugate; its gyro part (sigma sin phi, -cos phi) is -j times that. The
        filter's H = 1 / (1 - x^2 + j sqrt2 x) at x = tan(theta / 2) / K is (1 - x^2 - j sqrt2 x) / (1 + x^4).
        Plain floats: about half the cost of the same in complex numbers.
        """
        blades, inv_h2 = self.blades, self.inv_hover2
        tan, cos, sin = math.tan, math.cos, math.sin
        hh = 0.5 * h_s
        one_r = one_i = 0.0  # sum of b r^2 e^(j sigma phi) (filtered): the rotor tones, in-plane
        bp = 0.0  # sum of r^2 cos(B phi) (filtered): the blade-pass tones, along z
        arm_r = arm_i = 0.0  # the same, each about its arm's across axis
        if lpf is not None and blades == 2:  # the shipped chip: a filter and two-blade props, the hot case
            ik = 1.0 / lpf.k
            for w, p, (b, sigma, ax, ay) in zip(speeds, self.phase, self.rotors):
                if w <= 0.0:
                    continue
                r2 = w * w * inv_h2
                c, s = cos(p), sin(p)
                t = tan(w * hh)
                x = t * ik
                x2 = x * x
                d = b * r2 / (1.0 + x2 * x2)
                hr, hi = (1.0 - x2) * d, -SQRT2 * x * d
                one_r += hr * c - hi * s
                one_i += sigma * (hr * s + hi * c)
                u = 1.0 - t * t  # tan(2 a) = 2 tan(a) / (1 - tan(a)^2): one tan for both tones
                if u != 0.0:
                    x = 2.0 * t / u * ik
                    x2 = x * x
                    cb = r2 * ((1.0 - x2) * (c * c - s * s) + SQRT2 * x * (2.0 * c * s)) / (1.0 + x2 * x2)
                else:  # the blade-pass tone exactly at half the internal rate: the filter's zero
                    cb = 0.0
                bp += cb
                arm_r += cb * ax
                arm_i += cb * ay
        else:
            ik = 1.0 / lpf.k if lpf is not None else 0.0
            for w, p, (b, sigma, ax, ay) in zip(speeds, self.phase, self.rotors):
                if w <= 0.0:
                    continue
                r2 = w * w * inv_h2
                c, s = cos(p), sin(p)
                cb, sb = cos(blades * p), sin(blades * p)
                if ik:
                    x = tan(w * hh) * ik
                    x2 = x * x
                    d = b * r2 / (1.0 + x2 * x2)
                    hr, hi = (1.0 - x2) * d, -SQRT2 * x * d
                    c, s = hr * c - hi * s, hr * s + hi * c
                    x = tan(blades * w * hh) * ik
                    x2 = x * x
                    cb = r2 * ((1.0 - x2) * cb + SQRT2 * x * sb) / (1.0 + x2 * x2)
                else:
                    c, s = b * r2 * c, b * r2 * s
                    cb = r2 * cb
                one_r += c
                one_i += sigma * s
                bp += cb
                arm_r += cb * ax
                arm_i += cb * ay
        g_xy, a_xy, z = lanes
        acc, gyr, ratio = self.accel, self.gyro, self.ratio
        # -j (one_r + j one_i) = one_i - j one_r
        return (g_xy + complex(gyr * (one_i + ratio * arm_r), gyr * (ratio * arm_i - one_r)),
                a_xy + complex(acc * one_r, acc * one_i), z + complex(0.0, ratio * acc * bp))
