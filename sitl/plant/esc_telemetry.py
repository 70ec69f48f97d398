"""Rotor speeds as the ESCs report them over bidirectional DShot: delayed, noisy, quantised.

``EscTelemetry`` (``EscTelemetrySpec``, autopilot/core/vehicle.py) keeps the
true rotor speeds it is shown (``record``, once per physics step) and
answers ``report`` at a sample's time with, per rotor:

1. the true speed ``delay_s`` earlier, interpolated linearly between the
   recorded steps (the earliest recorded one before the history starts);
2. in mechanical rpm, Omega 60 / (2 pi), plus white noise of std
   ``rpm_noise`` from the telemetry's own seeded stream (sitl/plant/sensors.py
   ``Normals``, stream ``NOISE_STREAM``; four draws a report, always, so the
   stream does not depend on what the rotors do);
3. with ``motor_poles`` > 0, quantised as bidirectional DShot carries it
   (``dshot_rpm``): the ESC sends its electrical period in microseconds as
   a 9-bit mantissa and a 3-bit left shift, the flight controller turns it
   into eRPM / 100 = round(600000 / period) and divides by the pole pairs
   (Betaflight src/main/drivers/dshot.c, dshot_decode_eRPM_telemetry_value
   and erpmToRpm; PX4's MOT_POLE_COUNT does the same);
4. rounded to whole rpm, never negative (ESC_STATUS carries int32 rpm,
   negative only for reverse rotation); a stopped rotor reports 0.

What is reported is the mechanical rpm, as PX4 publishes it in esc_status
and ESC_STATUS.rpm defines it, not the eRPM on the wire.
"""

from __future__ import annotations

import math
from collections import deque

from autopilot.core.vehicle import EscTelemetrySpec
from sitl.plant.sensors import Normals
from sitl.plant.state import Vec4

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
Rpm4 = tuple[int, int, int, int]
_MANTISSA_MAX = 511  # 9 bits
_SHIFT_MAX = 7  # 3 bits; the code 0x0fff (shift 7, mantissa 511) means "stopped"
NOISE_STREAM = 1  # the sensor noise is stream 0 of the same seed


def dshot_rpm(rpm: float, pole_pairs: int) -> float:
    """``rpm`` (mechanical) after a bidirectional DShot report and its decoding.

    The ESC truncates its period to whole microseconds and drops low bits until it fits the 9-bit
    mantissa; a period past the longest code (a very slow motor) reads as stopped, 0.
    """
    if rpm <= 0.0:
        return 0.0
    period_us = int(60e6 / (rpm * pole_pairs))
    shift = period_us.bit_length() - 9 if period_us > _MANTISSA_MAX else 0  # halvings until it fits 9 bits
    period_us >>= shift
    if period_us == 0 or shift > _SHIFT_MAX or (shift == _SHIFT_MAX and period_us == _MANTISSA_MAX):
        return 0.0
    p = period_us << shift
    erpm_100 = (600_000 + p // 2) // p
    return erpm_100 * 100.0 / pole_pairs


class EscTelemetry:
    """The four ESCs' reports for one plant: history for the delay, a seeded noise stream."""

    def __init__(self, spec: EscTelemetrySpec, seed: int) -> None:
        if spec.motor_poles % 2:
            raise ValueError(f"esc_telemetry.motor_poles {spec.motor_poles}: a motor has an even number of poles")
        self.delay_s = float(spec.delay_s)
        self.noise_rpm = float(spec.rpm_noise)
        self.pole_pairs = int(spec.motor_poles) // 2
        self._normals = Normals(seed, NOISE_STREAM)
        self._history: deque[tuple[float, Vec4]] = deque()

    def record(self, t_s: float, speeds: Vec4) -> None:
        """The true rotor speeds (rad/s) at ``t_s``; a time not after the last one recorded is ignored."""
        h = self._history
        if h and t_s <= h[-1][0]:
            return
        h.append((t_s, speeds))
        target = t_s - self.delay_s
        while len(h) > 2 and h[1][0] <= target:  # keep the newest sample at or before the report's time
            h.popleft()

    def true_speeds(self, t_s: float) -> Vec4:
        """The recorded speeds at ``t_s``: linear between records, the first before them, the last after."""
        h = self._history
        if not h:
            return (0.0, 0.0, 0.0, 0.0)
        t0, s0 = h[0]
        if t_s <= t0:
            return s0
        for t1, s1 in h:
            if t1 >= t_s:
                f = (t_s - t0) / (t1 - t0)
                return (s0[0] + f * (s1[0] - s0[0]), s0[1] + f * (s1[1] - s0[1]),
                        s0[2] + f * (s1[2] - s0[2]), s0[3] + f * (s1[3] - s0[3]))
            t0, s0 = t1, s1
        return s0

    def report(self, t_s: float) -> Rpm4:
        """The rpm the ESCs report at ``t_s``: the speeds ``delay_s`` before it, noisy and quantised."""
        speeds = self.true_speeds(t_s - self.delay_s)
        pairs, sd = self.pole_pairs, self.noise_rpm
        z = self._normals.take(4)
        if not pairs:  # no DShot quantisation: unrolled, every sample pays for it
            w1, w2, w3, w4 = speeds
            r1, r2 = round(w1 * RPM_PER_RAD_S + sd * z[0]), round(w2 * RPM_PER_RAD_S + sd * z[1])
            r3, r4 = round(w3 * RPM_PER_RAD_S + sd * z[2]), round(w4 * RPM_PER_RAD_S + sd * z[3])
            return (r1 if w1 > 0.0 and r1 > 0 else 0, r2 if w2 > 0.0 and r2 > 0 else 0,
                    r3 if w3 > 0.0 and r3 > 0 else 0, r4 if w4 > 0.0 and r4 > 0 else 0)
        out = []
        for w, n in zip(speeds, z):
            if w <= 0.0:
                out.append(0)
                continue
            out.append(max(0, round(dshot_rpm(w * RPM_PER_RAD_S + sd * n, pairs))))
        return (out[0], out[1], out[2], out[3])
