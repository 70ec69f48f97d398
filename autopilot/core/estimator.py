"""State estimation from the IMU and barometer: attitude and vertical channel.

Attitude: gyro integration with the exact exponential map (trapezoidal rate over the sample interval, so a
flip's ramps do not bias the integral) plus a small accelerometer tilt correction, Mahony-style. The correction
assumes the specific force points along -gravity, which is false in a flip (thrust cut to 0.2 g and rotating)
or in a hard manoeuvre, so it is gated off when |a| is far from g or the body rate is high, and faded in after.

Rotor vibration: the tilt correction and the |a| trust gate read the accelerometer through a low-pass
(``accel_cutoff_hz``; autopilot/core/accel_lowpass.py says which and why). The vertical channel integrates the
raw accelerometer: vibration averages out in the integral, and a filter's lag would change altitude hold.
In flight the gate and the correction take every other sample of the low-pass, each standing for two (twice
the gain and the time): the correction runs at 0.2 1/s behind a 10 Hz filter, and this halves their cost.
On the ground (motors off, or aligning) every sample: the alignment times its agreement by them.

Alignment on the ground (``motors_off``: the daemon disarmed, so the accelerometer sees gravity alone):

- for the first ``align_window_s`` the tilt is the running mean of the accelerometer (yaw integrated from the
  gyro), recomputed each sample; at the end the low-pass is started at the mean, so it has no transient to
  settle. A window that sees a sample with the motors on ends there (an airborne start without
  ``reset_attitude``: the single-sample tilt, as before);
- then the correction runs at ``rest_gain_1_s`` (no fade-in) instead of ``accel_gain_1_s``;
- ``tilt_aligned`` turns true once the filtered accel has agreed with the estimate's "up" within
  ``align_tol_rad`` for ``align_hold_s`` (PX4's tilt alignment; arming waits for it). With the motors off it
  is re-checked every sample, so a vehicle moved or knocked on the ground must settle again; with the motors
  on it is left as it was (in flight the accel is not gravity). ``reset_attitude`` (an airborne start: a
  vehicle that aligned on the ground and flew since) marks it aligned.

Gyro bias: the Mahony integral term, ``gyro_bias_rad_s``, taken off the gyro here and, by the flight core,
off the rate loop's. With the motors off the vehicle is still and the correction's steady part is the bias
(``rest_bias_gain_1_s2``). In flight (``bias_gain_1_s2``, 0 by default) it is not: a thrust-only
accelerometer reads "level" in any steady hover, so the correction sees the estimate's own tilt, which the
rate loop holds level, and a bias that walks after take-off turns the vehicle unseen (about 0.15 deg/s on
the realistic vehicle; the plant has no drag or GPS that would show it).

Vertical: z (NED, m, positive down) and vz from the accelerometer rotated to NED, corrected by a height
measurement (barometer, else GPS altitude; which, and its innovation check: autopilot/core/height_fusion.py)
with a second-order complementary filter; used for altitude hold and the flip's recovery. At rest with the
motors off (the accelerometer reads gravity, the gyro nothing) the vertical speed is zero: a zero-velocity
update pulls it there, so an estimate without a height source does not run away on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.core.accel_lowpass import lowpass_coefficients
from autopilot.core.frames import QUAT_IDENTITY, Quat, Vec3, q_from_euler, q_integrate, q_to_euler
from autopilot.core.height_fusion import HeightFusion


@dataclass(frozen=True, slots=True)
class EstimatorGains:
    accel_gain_1_s: float  # tilt correction bandwidth when trusted (PX4 ATT_W_ACC)
    accel_fade_in_s: float  # correction ramps up over this long once trusted again
    accel_trust_band_g: float  # | |a|/g - 1 | below this: accel trusted
    rate_gate_rad_s: float  # above this |w|: accel ignored
    accel_cutoff_hz: float  # the tilt correction's accel low-pass (PX4 IMU_ACCEL_CUTOFF); 0: off
    align_window_s: float  # initial tilt from the mean accel over this long at rest
    rest_gain_1_s: float  # tilt correction bandwidth with the motors off, no fade-in
    bias_gain_1_s2: float  # gyro bias: the correction's integral gain in flight (Mahony's k_i)
    rest_bias_gain_1_s2: float  # ... with the motors off
    gyro_bias_max_rad_s: float  # the bias estimate's bound
    align_tol_rad: float  # aligned: filtered accel within this of the estimate's up ...
    align_hold_s: float  # ... for this long
    baro_pos_gain_1_s: float  # complementary filter: position
    baro_vel_gain_1_s2: float  # complementary filter: velocity
    gravity_m_s2: float


_BIAS_ERR_MAX2 = math.sin(math.radians(1.0)) ** 2  # the bias integrates while the tilt error is below 1 deg
ZUPT_GAIN_1_S = 5.0  # at rest, motors off: vz pulled to 0 at this rate


class Estimator:
    __slots__ = ("gains", "q", "_prev_gyro", "z_m", "vz_m_s", "_initialised", "_z_initialised", "accel_trusted",
                 "_trusted_s", "height", "_aligning", "_align_s", "_align_n", "_align_sum", "_filt_dt",
                 "_b0", "_a1", "_a2", "_coefs", "_filt", "tilt_aligned", "_agree_s", "_align_tol_sin2", "_err",
                 "_err_alpha", "gyro_bias_rad_s", "_gate_skip")

    def __init__(self, gains: EstimatorGains) -> None:
        self.gains = gains
        self.q: Quat = QUAT_IDENTITY
        self._prev_gyro: Vec3 | None = None
        self.z_m = 0.0
        self.vz_m_s = 0.0
        self._initialised = False
        self._z_initialised = False
        self.accel_trusted = False
        self._trusted_s = 0.0
        self.height = HeightFusion()  # the height measurements and their health
        self._aligning = False  # in the alignment window: tilt from the running mean
        self._align_s = 0.0
        self._align_n = 0
        self._align_sum = (0.0, 0.0, 0.0)
        self._filt_dt = -1.0  # the coefficients' dt: recomputed only when dt changes
        self._b0, self._a1, self._a2 = 1.0, 0.0, 0.0
        self._coefs: dict[float, tuple[float, float, float]] = {}  # per dt seen: a lossy link alternates a few
        # Low-pass state (direct form I): per axis the last two inputs and outputs, x y z; None: start at the next
        # sample. DF I keeps signals, so a new dt (a lost sample) leaves a filter at rest where it is.
        self._filt: tuple[float, ...] | None = None
        self.tilt_aligned = False  # the arming check: PX4's tilt alignment
        self._agree_s = 0.0
        self._err: Vec3 | None = None  # m x p smoothed over align_hold_s (the check's, at rest only)
        self._err_alpha = 1.0
        self.gyro_bias_rad_s: Vec3 = (0.0, 0.0, 0.0)  # the integral term; subtracted from the gyro
        self._gate_skip = False  # in flight: the next sample skips the trust gate and the correction
        s_tol = math.sin(min(gains.align_tol_rad, 0.5 * math.pi))
        self._align_tol_sin2 = s_tol * s_tol

    @property
    def last_gyro_rad_s(self) -> Vec3:
        return self._prev_gyro if self._prev_gyro is not None else (0.0, 0.0, 0.0)

    def reset_attitude(self, q: Quat) -> None:
        """Attitude known (an airborne start): no alignment window, and aligned."""
        self.q = q
        self._initialised = True
        self._aligning = False
        self.tilt_aligned = True
        self._agree_s = self.gains.align_hold_s
        self._err = None  # the error history was the old q's

    @property
    def height_valid(self) -> bool:
        """A height measurement (baro or GPS) arrived within HEIGHT_TIMEOUT_S."""
        return self.height.valid

    def reset_vertical_to_baro(self) -> bool:
        """Restart the vertical channel at the last barometric altitude, at rest (arming on the
        ground: float32 sensor rounding leaves a slowly converging residue otherwise). Not to a GPS fix:
        one noisy fix is worse than the filtered estimate."""
        baro = self.height.last_baro_m
        if baro is None or not self.height.baro_fresh:
            return False
        self.reset_vertical(-baro, 0.0)
        return True

    def reset_vertical(self, z_m: float, vz_m_s: float = 0.0) -> None:
        self.z_m, self.vz_m_s, self._z_initialised = z_m, vz_m_s, True

    def _tilt_from_accel(self, accel: Vec3, yaw_rad: float) -> Quat:  # with this yaw, body z along -accel
        ax, ay, az = accel
        roll = math.atan2(-ay, -az)
        pitch = math.atan2(ax, math.sqrt(ay * ay + az * az))
        return q_from_euler(roll, pitch, yaw_rad)

    def _set_filter(self, dt_s: float) -> None:
        self._filt_dt = dt_s
        c = self._coefs.get(dt_s)
        if c is None:
            if len(self._coefs) >= 16:  # a jittering dt: keep the table small
                self._coefs.clear()
            c = self._coefs[dt_s] = lowpass_coefficients(self.gains.accel_cutoff_hz, dt_s)
        self._b0, self._a1, self._a2 = c
        hold = self.gains.align_hold_s
        self._err_alpha = dt_s / (hold + dt_s) if hold > 0.0 else 1.0

    def _start_filter(self, a: Vec3) -> None:
        """The low-pass at rest at ``a``: its output is ``a`` from the first sample on."""
        ax, ay, az = a
        self._filt = (ax, ax, ax, ax, ay, ay, ay, ay, az, az, az, az)

    def _align_step(self, accel: Vec3, motors_off: bool, dt_s: float) -> None:
        """One sample of the alignment window (before the gyro integration): the tilt from the running mean."""
        g = self.gains
        sx, sy, sz = self._align_sum
        ax, ay, az = accel
        sx, sy, sz = sx + ax, sy + ay, sz + az
        self._align_sum = (sx, sy, sz)
        n = self._align_n = self._align_n + 1
        self._align_s += dt_s
        inv = 1.0 / n
        mean = (sx * inv, sy * inv, sz * inv)
        if math.sqrt(mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]) > 0.5 * g.gravity_m_s2:
            self.q = self._tilt_from_accel(mean, q_to_euler(self.q)[2])  # (in free fall: the gyro alone)
        if not motors_off or self._align_s >= g.align_window_s - 1e-9:
            self._aligning = False
            self._start_filter(mean)

    def update(self, gyro_rad_s: Vec3, accel_m_s2: Vec3, baro_alt_m: float | None, dt_s: float,
               motors_off: bool = False, elapsed_s: float | None = None, gps_alt_m: float | None = None) -> None:
        """One sample in; the estimate is then ``q``, ``z_m``, ``vz_m_s``, ``accel_trusted``, ``tilt_aligned``
        (no snapshot object: one per step cost more than the vertical channel). ``motors_off``: the
        vehicle is on the ground with its rotors stopped (disarmed), so the accelerometer sees gravity alone.
        ``elapsed_s``: the sensor time since the last sample when it is longer than the step ``dt_s`` (a gap
        the control step is clamped across): the attitude turns through all of it, see below. ``gps_alt_m``:
        a GPS fix's altitude that arrived since the last sample, the height source without a barometer."""
        g = self.gains
        if dt_s != self._filt_dt:
            self._set_filter(dt_s)
        if not self._initialised:
            self._initialised = True
            self._aligning = True
            self._align_s, self._align_n, self._align_sum = 0.0, 0, (0.0, 0.0, 0.0)
        gx, gy, gz = gyro_rad_s
        ox, oy, oz = self._prev_gyro if self._prev_gyro is not None else gyro_rad_s
        self._prev_gyro = gyro_rad_s
        bx, by, bz = self.gyro_bias_rad_s
        wx, wy, wz = 0.5 * (ox + gx) - bx, 0.5 * (oy + gy) - by, 0.5 * (oz + gz) - bz
        ax, ay, az = accel_m_s2
        if self._aligning:
            self._align_step(accel_m_s2, motors_off, dt_s)
        f = self._filt
        if f is None:  # after reset_attitude: the low-pass starts at this sample
            self._start_filter(accel_m_s2)
            f = self._filt
            assert f is not None
        # The low-pass, per axis (direct form I): y = b0 (x + 2 x1 + x2) - a1 y1 - a2 y2.
        b0, a1, a2 = self._b0, self._a1, self._a2
        x1x, x2x, y1x, y2x, x1y, x2y, y1y, y2y, x1z, x2z, y1z, y2z = f
        fx = b0 * (ax + x1x + x1x + x2x) - a1 * y1x - a2 * y2x
        fy = b0 * (ay + x1y + x1y + x2y) - a1 * y1y - a2 * y2y
        fz = b0 * (az + x1z + x1z + x2z) - a1 * y1z - a2 * y2z
        self._filt = (ax, x1x, fx, y1x, ay, x1y, fy, y1y, az, x1z, fz, y1z)
        # In flight the trust gate and the correction take every other sample, each for two (module docstring).
        ground = motors_off or self._aligning
        skip = self._gate_skip and not ground
        self._gate_skip = not ground and not skip
        if not skip:
            m = 1.0 if ground else 2.0
            dt_c = m * dt_s
            f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
            gate = g.rate_gate_rad_s
            band = g.accel_trust_band_g
            dev = f_norm / g.gravity_m_s2 - 1.0
            trusted = -band < dev and dev < band and gx * gx + gy * gy + gz * gz < gate * gate
            self.accel_trusted = trusted
            # A thrust-only accelerometer cannot tell tilt from horizontal acceleration; after a maneuver, the
            # fade-in keeps the correction from dragging a still-tilted estimate to level before the vehicle is.
            if trusted and not self._aligning:
                self._trusted_s += dt_c
                # Measured up vs the up the estimate predicts, both in body (Mahony); the specific force at rest
                # points up (away from gravity): it is the measured "up".
                inv = 1.0 / f_norm
                mx, my, mz = fx * inv, fy * inv, fz * inv
                # Predicted up in body: -R(q)^T e3, the negated third row of R (eq 3).
                qw, qx, qy, qz = self.q
                px = -2.0 * (qx * qz - qw * qy)
                py = -2.0 * (qy * qz + qw * qx)
                pz = -(1.0 - 2.0 * (qx * qx + qy * qy))
                ex, ey, ez = my * pz - mz * py, mz * px - mx * pz, mx * py - my * px
                if motors_off:
                    # On the ground, rotors stopped: gravity alone, so correct fast, and check the agreement:
                    # |m x p| = sin of the angle between them (m . p > 0: the near one), m x p averaged over
                    # the hold time first, so what is left of a vibration's ripple averages out.
                    k = g.rest_gain_1_s
                    e = self._err
                    if e is None:
                        cx, cy, cz = ex, ey, ez
                    else:
                        al = self._err_alpha
                        cx, cy, cz = e[0] + al * (ex - e[0]), e[1] + al * (ey - e[1]), e[2] + al * (ez - e[2])
                    self._err = (cx, cy, cz)
                    if cx * cx + cy * cy + cz * cz < self._align_tol_sin2 and mx * px + my * py + mz * pz > 0.0:
                        self._agree_s += dt_s
                        if self._agree_s >= g.align_hold_s - 1e-9:
                            self.tilt_aligned = True
                    else:
                        self._agree_s = 0.0
                        self.tilt_aligned = False
                else:
                    fade, t = g.accel_fade_in_s, self._trusted_s
                    k = g.accel_gain_1_s if t >= fade else g.accel_gain_1_s * (t / fade)  # faded in: no division
                k *= m
                wx, wy, wz = wx + k * ex, wy + k * ey, wz + k * ez
                # The integral term: the correction's steady part is the gyro bias (module docstring). Not while the
                # error is large (an alignment, a recovery): that is attitude, and would turn the vehicle after.
                ki = g.rest_bias_gain_1_s2 if motors_off else g.bias_gain_1_s2
                if ki != 0.0 and ex * ex + ey * ey + ez * ez < _BIAS_ERR_MAX2:  # (in flight 0 by default: none)
                    ki *= dt_c
                    lim = g.gyro_bias_max_rad_s
                    bx, by, bz = bx - ki * ex, by - ki * ey, bz - ki * ez
                    self.gyro_bias_rad_s = (lim if bx > lim else (-lim if bx < -lim else bx),
                                            lim if by > lim else (-lim if by < -lim else by),
                                            lim if bz > lim else (-lim if bz < -lim else bz))
            else:
                if not trusted:
                    self._trusted_s = 0.0
                if motors_off:  # at rest but the accel untrusted (moved, knocked) or still in the window
                    self._agree_s = 0.0
                    self._err = None
                    self.tilt_aligned = False
        # Over the whole sensor time since the last sample, not the clamped step: across a gap the vehicle went on
        # turning (a 40 ms gap mid-flip integrated as 20 ms left the estimate 30 deg behind, the flip "level" 33
        # deg tilted). The trapezoid of the rates either side is exact while the held command's torque is constant.
        q = self.q = q_integrate(self.q, (wx, wy, wz), dt_s if elapsed_s is None else elapsed_s)
        # Vertical channel, NED: the z row of R(q) a (q_rotate's arithmetic, z only) plus gravity; raw accel.
        w, x, y, z = q
        az_ned = (az + w * (2.0 * (x * ay - y * ax))
                  + (x * (2.0 * (z * ax - x * az)) - y * (2.0 * (y * az - z * ay)))) + g.gravity_m_s2
        self.z_m += self.vz_m_s * dt_s + 0.5 * az_ned * dt_s * dt_s
        self.vz_m_s += az_ned * dt_s
        if motors_off and self.accel_trusted:  # at rest on the ground: the zero-velocity update
            k = ZUPT_GAIN_1_S * dt_s
            self.vz_m_s -= (k if k < 1.0 else 1.0) * self.vz_m_s
        self.z_m, self.vz_m_s, self._z_initialised = self.height.correct(
            self.z_m, self.vz_m_s, self._z_initialised, baro_alt_m, gps_alt_m, g.baro_pos_gain_1_s,
            g.baro_vel_gain_1_s2, dt_s)
