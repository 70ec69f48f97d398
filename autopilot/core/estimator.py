"""State estimation from the IMU and barometer: attitude and vertical channel.

Attitude: gyro integration with the exact exponential map (trapezoidal rate
over the sample interval, so a flip's ramps do not bias the integral) plus a
small accelerometer tilt correction, Mahony-style. The correction assumes the
specific force points along -gravity, which is false in a flip (thrust cut
to 0.2 g and rotating) or in a hard manoeuvre, so it is gated off when |a|
is far from g or the body rate is high, and faded in again after.

Rotor vibration: the tilt correction and the |a| trust gate read the
accelerometer through a low-pass (``accel_cutoff_hz``; autopilot/core/accel_lowpass.py
says which and why). The vertical channel integrates the raw accelerometer:
vibration averages out in the integral, and a filter's lag would change altitude hold.

Alignment on the ground (``motors_off``: the daemon disarmed, so the
accelerometer sees gravity alone):

- for the first ``align_window_s`` the tilt is the running mean of the
  accelerometer (yaw integrated from the gyro), recomputed each sample; at the
  end the low-pass is started at the mean, so it has no transient to settle.
  A window that sees a sample with the motors on ends there (an airborne start
  without ``reset_attitude``: the single-sample tilt, as before);
- then the correction runs at ``rest_gain_1_s`` (no fade-in) instead of
  ``accel_gain_1_s``;
- ``tilt_aligned`` turns true once the filtered accel has agreed with the
  estimate's "up" within ``align_tol_rad`` for ``align_hold_s`` (PX4's tilt
  alignment; arming waits for it). With the motors off it is re-checked every
  sample, so a vehicle moved or knocked on the ground must settle again; with
  the motors on it is left as it was (in flight the accel is not gravity).
  ``reset_attitude`` (an airborne start: a vehicle that aligned on the ground
  and flew since) marks it aligned.

Gyro bias: the Mahony integral term, ``gyro_bias_rad_s``, taken off the gyro here and, by the flight core,
off the rate loop's. With the motors off the vehicle is still and the correction's steady part is the bias
(``rest_bias_gain_1_s2``). In flight (``bias_gain_1_s2``, 0 by default) it is not: a thrust-only
accelerometer reads "level" in any steady hover, so the correction sees the estimate's own tilt, which the
rate loop holds level, and a bias that walks after take-off turns the vehicle unseen (about 0.15 deg/s on
the realistic vehicle; the plant has no drag or GPS that would show it).

Vertical: z (NED, m, positive down) and vz from the accelerometer rotated to
NED, corrected by a height measurement with a second-order complementary
filter; used for altitude hold and the flip's recovery. The height source is
the barometer when a sample carries one (the daemon reads HIL_SENSOR's
``fields_updated``), else GPS altitude (HIL_GPS, ~10 Hz: each fix corrects
with the time since the last one, so the filter's bandwidth does not depend
on the fix rate), as PX4's EKF2 falls back from baro to GPS height.
``height_valid`` says a measurement arrived within ``HEIGHT_TIMEOUT_S``:
without one the vertical channel is the accelerometer's double integral,
which walks away within seconds, and the commander refuses what needs it.

Health (PX4 EKF2's innovation checks): a measurement more than
``HEIGHT_GATE_M`` from the estimate is not fused; when they have all been
rejected for ``HEIGHT_REJECT_S`` the vertical channel is reset to the
measurement and ``height_resets`` counts it (the commander says so). At
rest with the motors off (the accelerometer reads gravity, the gyro
nothing) the vertical speed is zero: a zero-velocity update pulls it there,
so an estimate without a height source does not run away on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.core.accel_lowpass import lowpass_coefficients
from autopilot.core.frames import QUAT_IDENTITY, Quat, Vec3, q_from_euler, q_integrate, q_to_euler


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
HEIGHT_TIMEOUT_S = 1.0  # no height measurement for this long: ``height_valid`` false
HEIGHT_GATE_M = 2.0  # innovation gate (EKF2_GPS_P_GATE 5 sigma x EKF2_GPS_P_NOISE 0.5 m = 2.5 m; baro tighter)
HEIGHT_REJECT_S = 1.0  # measurements rejected this long: reset to the measurement
GPS_GAP_MAX_S = 0.5  # a GPS fix corrects with at most this much time since the last one
ZUPT_GAIN_1_S = 5.0  # at rest, motors off: vz pulled to 0 at this rate


class Estimator:
    __slots__ = ("gains", "q", "_prev_gyro", "z_m", "vz_m_s", "_initialised", "_z_initialised", "accel_trusted",
                 "_trusted_s", "_last_baro_m", "_aligning", "_align_s", "_align_n", "_align_sum", "_filt_dt",
                 "_b0", "_a1", "_a2", "_coefs", "_filt", "tilt_aligned", "_agree_s", "_align_tol_sin2", "_err",
                 "_err_alpha", "gyro_bias_rad_s", "_height_age_s", "_gps_gap_s", "_baro_age_s", "_rejected_s",
                 "height_resets", "last_innovation_m")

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
        self._last_baro_m: float | None = None
        self._aligning = False  # in the alignment window: tilt from the running mean
        self._align_s = 0.0
        self._align_n = 0
        self._align_sum = (0.0, 0.0, 0.0)
        self._filt_dt = -1.0  # the coefficients' dt: recomputed only when dt changes
        self._b0, self._a1, self._a2 = 1.0, 0.0, 0.0
        self._coefs: dict[float, tuple[float, float, float]] = {}  # per dt seen: a lossy link alternates a few
        # Low-pass state (direct form I): per axis the last two inputs and outputs, x y z; None: start at the
        # next sample. Direct form I keeps signals, not a mix of them and the coefficients, so a new dt (a lost
        # sample) leaves a filter at rest where it is: the transposed form's state jumps by (b0' - b0) x.
        self._filt: tuple[float, ...] | None = None
        self.tilt_aligned = False  # the arming check: PX4's tilt alignment
        self._agree_s = 0.0
        self._err: Vec3 | None = None  # m x p smoothed over align_hold_s (the check's, at rest only)
        self._err_alpha = 1.0
        self.gyro_bias_rad_s: Vec3 = (0.0, 0.0, 0.0)  # the integral term; subtracted from the gyro
        self._height_age_s = math.inf  # since the last height measurement (baro or GPS)
        self._baro_age_s = math.inf  # since the last barometer sample: GPS height only without one
        self._gps_gap_s = 0.0  # since the last GPS fix (its correction's time step)
        self._rejected_s = 0.0  # measurements rejected by the innovation gate for this long
        self.height_resets = 0  # vertical channel reset to a measurement after persistent rejection
        self.last_innovation_m = 0.0  # measured minus estimated height of the last measurement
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
        return self._height_age_s < HEIGHT_TIMEOUT_S

    def reset_vertical_to_baro(self) -> bool:
        """Restart the vertical channel at the last barometric altitude, at rest (arming on the
        ground: float32 sensor rounding leaves a slowly converging residue otherwise). Not to a GPS fix:
        one noisy fix is worse than the filtered estimate."""
        if self._last_baro_m is None or self._baro_age_s >= HEIGHT_TIMEOUT_S:
            return False
        self.reset_vertical(-self._last_baro_m, 0.0)
        return True

    def reset_vertical(self, z_m: float, vz_m_s: float = 0.0) -> None:
        self.z_m = z_m
        self.vz_m_s = vz_m_s
        self._z_initialised = True

    def _tilt_from_accel(self, accel: Vec3, yaw_rad: float) -> Quat:
        # The attitude with this yaw whose body z matches -accel.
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
               motors_off: bool = False, gps_alt_m: float | None = None) -> None:
        """One sample in; the estimate is then ``q``, ``z_m``, ``vz_m_s``, ``accel_trusted``, ``tilt_aligned``
        (no snapshot object: one per step cost more than the vertical channel). ``motors_off``: the
        vehicle is on the ground with its rotors stopped (disarmed), so the accelerometer sees gravity alone."""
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
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        gate = g.rate_gate_rad_s
        band = g.accel_trust_band_g
        dev = f_norm / g.gravity_m_s2 - 1.0
        trusted = -band < dev and dev < band and gx * gx + gy * gy + gz * gz < gate * gate
        self.accel_trusted = trusted
        # A thrust-only accelerometer cannot tell tilt from horizontal
        # acceleration; after a maneuver, the fade-in keeps the correction from
        # dragging a still-tilted estimate to level before the vehicle is.
        if trusted and not self._aligning:
            self._trusted_s += dt_s
            # Measured up vs the up the current estimate predicts, both in body (Mahony).
            # The specific force at rest points up (away from gravity): it is the measured "up".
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
                fade = g.accel_fade_in_s
                ramp = self._trusted_s / fade if fade > 0.0 else 1.0
                k = g.accel_gain_1_s * (ramp if ramp < 1.0 else 1.0)
            wx, wy, wz = wx + k * ex, wy + k * ey, wz + k * ez
            # The integral term: the correction's steady part is the gyro bias (module docstring). Not while
            # the error is large (an alignment, a recovery): that is attitude, and winding it into the bias
            # would turn the vehicle for seconds after.
            if ex * ex + ey * ey + ez * ez < _BIAS_ERR_MAX2:
                ki = (g.rest_bias_gain_1_s2 if motors_off else g.bias_gain_1_s2) * dt_s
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
        q = self.q = q_integrate(self.q, (wx, wy, wz), dt_s)
        # Vertical channel, NED: the z row of R(q) a (q_rotate's arithmetic, z only) plus gravity; the raw
        # accelerometer, which the integral averages.
        w, x, y, z = q
        az_ned = (az + w * (2.0 * (x * ay - y * ax))
                  + (x * (2.0 * (z * ax - x * az)) - y * (2.0 * (y * az - z * ay)))) + g.gravity_m_s2
        self.z_m += self.vz_m_s * dt_s + 0.5 * az_ned * dt_s * dt_s
        self.vz_m_s += az_ned * dt_s
        if motors_off and trusted:  # at rest on the ground: the zero-velocity update
            k = ZUPT_GAIN_1_S * dt_s
            self.vz_m_s -= (k if k < 1.0 else 1.0) * self.vz_m_s
        self._height_age_s += dt_s
        self._baro_age_s += dt_s
        self._gps_gap_s += dt_s
        if baro_alt_m is not None and math.isfinite(baro_alt_m):
            self._last_baro_m = baro_alt_m
            self._baro_age_s = 0.0
            self._fuse_height(baro_alt_m, dt_s)
        elif gps_alt_m is not None and math.isfinite(gps_alt_m):
            gap, self._gps_gap_s = self._gps_gap_s, 0.0
            if self._baro_age_s >= HEIGHT_TIMEOUT_S:  # the barometer first, as EKF2_HGT_REF
                self._fuse_height(gps_alt_m, gap if gap < GPS_GAP_MAX_S else GPS_GAP_MAX_S)

    def _fuse_height(self, height_m: float, dt_s: float) -> None:
        """One height measurement (m up), fused over ``dt_s``, or rejected by the innovation gate."""
        g = self.gains
        self._height_age_s = 0.0
        if not self._z_initialised:
            self.reset_vertical(-height_m)
        err = -height_m - self.z_m
        self.last_innovation_m = -err
        if abs(err) > HEIGHT_GATE_M:
            self._rejected_s += dt_s
            if self._rejected_s < HEIGHT_REJECT_S:
                return
            # vz too: what takes the estimate this far from the measurement is a vertical speed gone wrong.
            self.reset_vertical(-height_m, 0.0)
            self.height_resets += 1
            err = 0.0
        self._rejected_s = 0.0
        self.z_m += g.baro_pos_gain_1_s * err * dt_s
        self.vz_m_s += g.baro_vel_gain_1_s2 * err * dt_s
