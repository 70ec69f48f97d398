"""The ESO's harmonic state: an internal model of a tone in zeta, its gains and its prediction.

With a tone at w_t locked by autopilot/core/tone.py, an axis of the third-order observer
(autopilot/core/eso.py) gains a fourth state. Scaled by J, the model is

    w' = tau/J + z,   z' = zd,   zd' = zdd,   zdd' = -w_t^2 zd

so z = z_dc + o with a constant z_dc and a sinusoid o at w_t (o = -zdd / w_t^2, o' = zd). With w_t -> 0
it is the fourth-order GPI extension of eq 8. The model is discretised exactly (zero-order hold on
tau) and its four poles placed at exp(-w_o dt) like the other orders' (``eso.observer_gains``).

The law cancels the tone where it will be when the torque acts: the horizon the other orders use
(half a sample and the gyro filter's delay) plus the phase the rotors lose at w_t, behind a first-order
lag ``lag_s`` (the led rotor's, ``motor_lead_tau_s``), whose gain loss it also makes up:

    zeta_c = z_dc + g (o cos(w_t s) + (o'/w_t) sin(w_t s)),   g = hypot(1, w_t lag),
    s = horizon + atan(w_t lag) / w_t

A constant or slow disturbance keeps the plain prediction; only the tone is led.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class AxisModel(NamedTuple):
    """One axis's discrete model, gains and prediction, unrolled for the per-step loop."""

    a01: float
    a02: float
    a03: float
    a12: float
    a13: float
    a22: float
    a23: float
    a32: float
    a33: float
    l1: float
    l2: float
    l3: float
    l4: float
    k_d: float  # zeta_c = z + k_d zd + k_dd zdd
    k_dd: float


def tone_matrix(dt_s: float, tone_rad_s: float) -> np.ndarray:
    h, w = dt_s, tone_rad_s
    c, s = math.cos(w * h), math.sin(w * h)
    w2 = w * w
    return np.array([[1.0, h, (1.0 - c) / w2, (h - s / w) / w2],
                     [0.0, 1.0, s / w, (1.0 - c) / w2],
                     [0.0, 0.0, c, s / w],
                     [0.0, 0.0, -w * s, c]])


def current_gains(a: np.ndarray, pole: float) -> np.ndarray:
    """Current-estimator gains placing every pole at ``pole`` (Ackermann on the predictor form, then
    L = A^-1 L_p, since eig((I - L C) A) = eig(A - A L C))."""
    n = a.shape[0]
    c = np.zeros((1, n))
    c[0, 0] = 1.0
    obs = np.vstack([c @ np.linalg.matrix_power(a, i) for i in range(n)])
    coeffs = np.poly(np.full(n, pole))
    phi = sum(coef * np.linalg.matrix_power(a, n - i) for i, coef in enumerate(coeffs))
    e_n = np.zeros(n)
    e_n[-1] = 1.0
    l_pred = phi @ np.linalg.solve(obs, e_n)
    return np.asarray(np.linalg.solve(a, l_pred))


def third_order_axis(dt_s: float, gains: tuple[float, ...], horizon_s: float) -> AxisModel:
    """The plain third-order axis in the same shape (no fourth state), for axes without a tone."""
    h = dt_s
    l1, l2, l3 = gains
    return AxisModel(h, 0.5 * h * h, 0.0, h, 0.0, 1.0, 0.0, 0.0, 0.0, l1, l2, l3, 0.0, horizon_s, 0.0)


def tone_axis(dt_s: float, bandwidth_rad_s: float, tone_rad_s: float, horizon_s: float,
              lag_s: float) -> AxisModel:
    a = tone_matrix(dt_s, tone_rad_s)
    lg = current_gains(a, math.exp(-bandwidth_rad_s * dt_s))
    w = tone_rad_s
    g = math.hypot(1.0, w * lag_s)
    s = horizon_s + math.atan(w * lag_s) / w
    k_d = g * math.sin(w * s) / w
    k_dd = (1.0 - g * math.cos(w * s)) / (w * w)
    return AxisModel(float(a[0, 1]), float(a[0, 2]), float(a[0, 3]), float(a[1, 2]), float(a[1, 3]),
                     float(a[2, 2]), float(a[2, 3]), float(a[3, 2]), float(a[3, 3]),
                     float(lg[0]), float(lg[1]), float(lg[2]), float(lg[3]), k_d, k_dd)


def observer_gains(order: int, bandwidth_rad_s: float, dt_s: float) -> tuple[float, ...]:
    """Current-estimator gains placing all poles at exp(-w_o dt) (scaled model; ``current_gains``)."""
    dt = dt_s
    if order == 2:
        a = np.array([[1.0, dt], [0.0, 1.0]])
    elif order == 3:
        a = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    else:
        raise ValueError(f"ESO order must be 2 or 3, got {order}")
    return tuple(float(x) for x in current_gains(a, math.exp(-bandwidth_rad_s * dt_s)))
