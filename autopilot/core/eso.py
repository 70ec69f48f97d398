"""Extended State Observer for the body rates and the total disturbance (paper eq 8).

Per axis the model is J w_dot = tau + zeta with zeta, the total disturbance (-w x Jw + G_a + xi, N m), as an
extended state. The paper's printed gains are garbled (paper-notes "ESO"); this is a discrete observer with all
poles at p = exp(-w_o dt), in predictor-corrector (current estimator) form on the exact zero-order-hold model.
Second order (paper eq 8):

    predict:  w-   = w^ + dt (tau/J + zeta^/J),   zeta- = zeta^
    correct:  e = w_meas - w-;  w^ = w- + L1 e;  zeta^ = zeta- + L2 e
    L1 = 1 - p^2,  L2 = J (1 - p)^2 / dt

Its error dynamics have the pole at z = p for any w_o dt, so unlike forward Euler (unstable for
w_o dt > 2) it stays stable far above w_o dt = 1.

Third order (optional, ``order=3``) adds zeta_dot as a state (a GPI-style extension; the paper's eq 10 carries a
zeta^_dot term, and its "third-order Hurwitz polynomial"). It tracks the paper's 50 rad/s disturbance with less
lag, and lets the law use the disturbance predicted at the middle of the interval the torque will act over,
zeta^ + zeta^_dot * horizon, instead of the estimate one sample old. Gains come from Ackermann's formula on the
scaled model (zeta / J in rad/s^2, so one gain set serves all axes), computed only when dt changes.

The observer must be fed the torque that will act over each coming interval (after allocation, through the
motor-lag and delay model in autopilot/core/motor_model.py), never the unsaturated command: it winds up otherwise.

An axis on which autopilot/core/tone.py has locked a periodic disturbance runs a fourth,
harmonic state instead (autopilot/core/eso_tone.py) until the tone goes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.core.eso_tone import AxisModel, observer_gains, third_order_axis, tone_axis
from autopilot.core.frames import ZERO3, Vec3


@dataclass(frozen=True, slots=True)
class EsoGains:
    bandwidth_rad_s: float  # w_o: every observer pole at exp(-w_o dt) (ADRC_ESO_BW)
    order: int  # 2: (w, zeta) as in eq 8; 3: adds zeta_dot (ADRC_ESO_ORDER)
    predict_samples: float  # order 3: use zeta at t + this many samples (mid-interval)
    # The gyro filter's delay (autopilot/core/gyro_filter.py): the observer, fed the filtered gyro and the
    # torque through the same low-pass, estimates the filtered system, this much behind the vehicle; the
    # law gets the rate and (order 3) the disturbance predicted across it.
    measurement_delay_s: float = 0.0
    # The rotors' lag behind the lead, made up in a locked tone's prediction (autopilot/core/eso_tone.py).
    tone_lag_s: float = 0.0


GAIN_CACHE_MAX = 16
NO_TONES = (0.0, 0.0, 0.0)


class Eso:
    """Three decoupled observers (roll, pitch, yaw) in plain floats."""

    __slots__ = ("_inertia", "_inv_j", "_gains", "_l", "_dt_s", "rate_hat", "_zs", "_zds", "tau_input_nm",
                 "_horizon_s", "zeta_hat_nm", "_gain_cache", "rate_ahead_rad_s", "predicts_rate", "_zdds",
                 "tones_rad_s", "_models", "_model_cache")

    def __init__(self, inertia_kg_m2: Vec3, gains: EsoGains) -> None:
        if gains.order not in (2, 3):
            raise ValueError(f"ESO order must be 2 or 3, got {gains.order}")
        self._inertia = inertia_kg_m2
        self._inv_j = (1.0 / inertia_kg_m2[0], 1.0 / inertia_kg_m2[1], 1.0 / inertia_kg_m2[2])
        self._gains = gains
        self._dt_s = -1.0
        # Gains per dt seen: a lossy link alternates between one and two sample periods, and Ackermann's formula
        # (numpy) costs ~60 us, thirty control steps' worth of arithmetic.
        self._gain_cache: dict[float, tuple[float, ...]] = {}
        self._l: tuple[float, ...] = (0.0, 0.0, 0.0)
        self._horizon_s = 0.0
        self.rate_hat: Vec3 = ZERO3
        # The rate measurement_delay_s ahead after each update (gains with a delay; else not kept).
        self.rate_ahead_rad_s: Vec3 = ZERO3
        self.predicts_rate = gains.measurement_delay_s > 0.0
        self._zs = [0.0, 0.0, 0.0]  # zeta / J, rad/s^2
        self._zds = [0.0, 0.0, 0.0]  # d/dt (zeta / J), rad/s^3 (order 3)
        self._zdds = [0.0, 0.0, 0.0]  # the harmonic state of an axis with a tone (eso_tone), rad/s^4
        self.tones_rad_s = NO_TONES  # per axis, the tone modelled (rad/s; 0: none): set_tones sets it
        self._models: tuple[AxisModel, ...] | None = None
        self._model_cache: dict[tuple[float, float], AxisModel] = {}
        self.tau_input_nm: Vec3 = ZERO3  # the torque acting over the coming interval: push_delivered sets it
        # zeta^ (N m), kept as a value: read every step for telemetry and the flight log.
        self.zeta_hat_nm: Vec3 = ZERO3

    @property
    def gains(self) -> EsoGains:
        return self._gains

    @property
    def observer_gains(self) -> tuple[float, ...]:
        """The gains in use (``observer_gains`` for the last dt stepped; zeros before the first step)."""
        return self._l

    @property
    def zeta_dot_hat_nm_s(self) -> Vec3:
        j, z = self._inertia, self._zds
        return (z[0] * j[0], z[1] * j[1], z[2] * j[2])

    def zeta_for_control_nm(self) -> Vec3:
        """The disturbance to cancel over the coming interval (predicted with order 3)."""
        j, h, z, zd = self._inertia, self._horizon_s, self._zs, self._zds
        return ((z[0] + h * zd[0]) * j[0], (z[1] + h * zd[1]) * j[1], (z[2] + h * zd[2]) * j[2])

    def set_gains(self, gains: EsoGains) -> None:
        """New bandwidth or order, keeping the estimates (applied at a step boundary)."""
        if gains.order not in (2, 3):
            raise ValueError(f"ESO order must be 2 or 3, got {gains.order}")
        if gains.order == 2:
            self._zds = [0.0, 0.0, 0.0]
            self.set_tones(NO_TONES)
        self._gains = gains
        self._model_cache = {}
        self._models = None
        self.predicts_rate = gains.measurement_delay_s > 0.0
        self._gain_cache = {}
        self._dt_s = -1.0

    def reset(self, rate_rad_s: Vec3, zeta_nm: Vec3 = ZERO3) -> None:
        self.rate_hat = rate_rad_s
        self._zs = [zeta_nm[i] * self._inv_j[i] for i in range(3)]
        j = self._inertia
        self.zeta_hat_nm = (self._zs[0] * j[0], self._zs[1] * j[1], self._zs[2] * j[2])
        self._zds = [0.0, 0.0, 0.0]
        self._zdds = [0.0, 0.0, 0.0]
        self.tones_rad_s = NO_TONES
        self._models = None
        self.tau_input_nm = ZERO3

    def set_inertia(self, inertia_kg_m2: Vec3) -> None:
        """A new J (inertia_estimate.py) at a step boundary: z = w_dot - tau / J re-expressed, w_dot carried over."""
        old, t, zs = self._inv_j, self.tau_input_nm, self._zs
        inv = (1.0 / inertia_kg_m2[0], 1.0 / inertia_kg_m2[1], 1.0 / inertia_kg_m2[2])
        for i in range(3):
            zs[i] += t[i] * (old[i] - inv[i])
        self._inertia, self._inv_j = inertia_kg_m2, inv
        self.zeta_hat_nm = (zs[0] * inertia_kg_m2[0], zs[1] * inertia_kg_m2[1], zs[2] * inertia_kg_m2[2])

    @property
    def zeta_hat_rad_s2(self) -> Vec3:  # zeta^ / J per axis
        z = self._zs
        return (z[0], z[1], z[2])

    @property
    def zeta_slow_rad_s2(self) -> Vec3:
        """zeta^ / J without a locked tone's sinusoid o = -zdd / w^2 (eso_tone): what is left is slow."""
        z, zdd, w = self._zs, self._zdds, self.tones_rad_s
        if w == NO_TONES:
            return (z[0], z[1], z[2])
        return tuple(z[i] + zdd[i] / (w[i] * w[i]) if w[i] > 0.0 else z[i] for i in range(3))  # type: ignore[return-value]

    def set_tones(self, tones_rad_s: Vec3) -> None:
        """Per axis, the tone to model from the next step (rad/s; 0: none). Order 3 only."""
        if tones_rad_s == self.tones_rad_s or (self._gains.order != 3 and tones_rad_s != NO_TONES):
            return
        old, zdd = self.tones_rad_s, self._zdds
        for i in range(3):
            # The sinusoid o = -zdd / w^2 carries over to a new frequency; a new tone starts from none.
            zdd[i] = zdd[i] * (tones_rad_s[i] / old[i]) ** 2 if old[i] > 0.0 and tones_rad_s[i] > 0.0 else 0.0
        self.tones_rad_s = (tones_rad_s[0], tones_rad_s[1], tones_rad_s[2])
        self._models = None

    def _axis_model(self, tone_rad_s: float, dt_s: float) -> AxisModel:
        if tone_rad_s <= 0.0:
            return third_order_axis(dt_s, self._l, self._horizon_s)
        key = (tone_rad_s, dt_s)
        m = self._model_cache.get(key)
        if m is None:
            if len(self._model_cache) >= GAIN_CACHE_MAX:
                self._model_cache.clear()
            g = self._gains
            m = self._model_cache[key] = tone_axis(dt_s, g.bandwidth_rad_s, tone_rad_s, self._horizon_s,
                                                   g.tone_lag_s)
        return m

    def _retune(self, dt_s: float) -> None:
        # Gains depend on dt; looked up only when dt changes (not per step).
        gains = self._gain_cache.get(dt_s)
        if gains is None:
            if len(self._gain_cache) >= GAIN_CACHE_MAX:
                self._gain_cache.clear()  # dt all over the place: bounded memory, recompute
            gains = self._gain_cache[dt_s] = observer_gains(self._gains.order, self._gains.bandwidth_rad_s, dt_s)
        self._l = gains
        g = self._gains
        self._horizon_s = g.predict_samples * dt_s + g.measurement_delay_s if g.order == 3 else 0.0
        self._dt_s = dt_s

    def update(self, rate_meas_rad_s: Vec3, dt_s: float) -> Vec3:
        """Advance one sample with a new rate measurement; returns the disturbance
        to cancel over the coming interval (``zeta_for_control_nm``, N m).

        Uses the torque recorded by ``push_delivered`` at the previous step as
        the input that acted over the interval just ended.
        """
        if abs(dt_s - self._dt_s) > 1e-12:  # jitter-free dt: gains cached
            self._retune(dt_s)
            self._models = None
        if self.tones_rad_s != NO_TONES:
            return self._update_tones(rate_meas_rad_s, dt_s)
        tx, ty, tz = self.tau_input_nm
        ix, iy, iz = self._inv_j
        wx, wy, wz = self.rate_hat
        mx, my, mz = rate_meas_rad_s
        zs, zds = self._zs, self._zds
        h = dt_s
        # Unrolled per axis: this runs every control step.
        if self._gains.order == 2:
            l1, l2 = self._l
            px = wx + h * (tx * ix + zs[0])
            py = wy + h * (ty * iy + zs[1])
            pz = wz + h * (tz * iz + zs[2])
            ex, ey, ez = mx - px, my - py, mz - pz
            z0 = zs[0] + l2 * ex
            z1 = zs[1] + l2 * ey
            z2 = zs[2] + l2 * ez
            d0 = d1 = d2 = 0.0
        else:
            l1, l2, l3 = self._l
            hh = 0.5 * h * h
            dx, dy, dz = zds
            px = wx + h * (tx * ix + zs[0]) + hh * dx
            py = wy + h * (ty * iy + zs[1]) + hh * dy
            pz = wz + h * (tz * iz + zs[2]) + hh * dz
            ex, ey, ez = mx - px, my - py, mz - pz
            z0 = zs[0] + (h * dx + l2 * ex)
            z1 = zs[1] + (h * dy + l2 * ey)
            z2 = zs[2] + (h * dz + l2 * ez)
            d0 = dx + l3 * ex
            d1 = dy + l3 * ey
            d2 = dz + l3 * ez
        nx, ny, nz = px + l1 * ex, py + l1 * ey, pz + l1 * ez
        # A sum is finite only if every term is: one check instead of nine.
        if not math.isfinite(nx + ny + nz + z0 + z1 + z2 + d0 + d1 + d2):
            # A non-finite sample must not poison the observer for good.
            self.reset(rate_meas_rad_s if math.isfinite(mx + my + mz) else ZERO3)
            return self.zeta_for_control_nm()
        self.rate_hat = (nx, ny, nz)
        if self.predicts_rate:  # the rate measurement_delay_s ahead on the model, with this step's input
            d = self._gains.measurement_delay_s
            self.rate_ahead_rad_s = (nx + d * (tx * ix + z0), ny + d * (ty * iy + z1), nz + d * (tz * iz + z2))
        zs[0], zs[1], zs[2] = z0, z1, z2
        zds[0], zds[1], zds[2] = d0, d1, d2
        jx, jy, jz = self._inertia
        self.zeta_hat_nm = (z0 * jx, z1 * jy, z2 * jz)
        k = self._horizon_s
        return ((z0 + k * d0) * jx, (z1 + k * d1) * jy, (z2 + k * d2) * jz)

    def _update_tones(self, meas: Vec3, dt_s: float) -> Vec3:
        """``update`` with a tone on some axis: each axis its own model (eso_tone), written out per axis."""
        models = self._models
        if models is None:
            models = self._models = tuple(self._axis_model(self.tones_rad_s[i], dt_s) for i in range(3))
        zs, zds, zdds = self._zs, self._zds, self._zdds
        (tx, ty, tz), (ix, iy, iz), (rx, ry, rz), (mx, my, mz) = self.tau_input_nm, self._inv_j, self.rate_hat, meas
        ux, uy, uz = tx * ix, ty * iy, tz * iz
        a01, a02, a03, a12, a13, a22, a23, a32, a33, l1, l2, l3, l4, k_d, k_dd = models[0]
        z, zd, zdd = zs[0], zds[0], zdds[0]
        pw = rx + dt_s * ux + a01 * z + a02 * zd + a03 * zdd
        e = mx - pw
        z0, d0, dd0 = z + a12 * zd + a13 * zdd + l2 * e, a22 * zd + a23 * zdd + l3 * e, a32 * zd + a33 * zdd + l4 * e
        w0, c0 = pw + l1 * e, z0 + k_d * d0 + k_dd * dd0
        a01, a02, a03, a12, a13, a22, a23, a32, a33, l1, l2, l3, l4, k_d, k_dd = models[1]
        z, zd, zdd = zs[1], zds[1], zdds[1]
        pw = ry + dt_s * uy + a01 * z + a02 * zd + a03 * zdd
        e = my - pw
        z1, d1, dd1 = z + a12 * zd + a13 * zdd + l2 * e, a22 * zd + a23 * zdd + l3 * e, a32 * zd + a33 * zdd + l4 * e
        w1, c1 = pw + l1 * e, z1 + k_d * d1 + k_dd * dd1
        a01, a02, a03, a12, a13, a22, a23, a32, a33, l1, l2, l3, l4, k_d, k_dd = models[2]
        z, zd, zdd = zs[2], zds[2], zdds[2]
        pw = rz + dt_s * uz + a01 * z + a02 * zd + a03 * zdd
        e = mz - pw
        z2, d2, dd2 = z + a12 * zd + a13 * zdd + l2 * e, a22 * zd + a23 * zdd + l3 * e, a32 * zd + a33 * zdd + l4 * e
        w2, c2 = pw + l1 * e, z2 + k_d * d2 + k_dd * dd2
        zs[0], zs[1], zs[2], zds[0], zds[1], zds[2], zdds[0], zdds[1], zdds[2] = z0, z1, z2, d0, d1, d2, dd0, dd1, dd2
        if not math.isfinite(w0 + w1 + w2 + c0 + c1 + c2 + dd0 + dd1 + dd2):
            self.reset(meas if math.isfinite(mx + my + mz) else ZERO3)
            return self.zeta_for_control_nm()
        self.rate_hat = (w0, w1, w2)
        if self.predicts_rate:
            d = self._gains.measurement_delay_s
            self.rate_ahead_rad_s = (w0 + d * (ux + z0), w1 + d * (uy + z1), w2 + d * (uz + z2))
        jx, jy, jz = self._inertia
        self.zeta_hat_nm = (z0 * jx, z1 * jy, z2 * jz)
        return (c0 * jx, c1 * jy, c2 * jz)

    def push_delivered(self, torque_nm: Vec3) -> None:
        """Record the torque that will act over the coming interval (input to the next update)."""
        self.tau_input_nm = torque_nm
