"""The tone tracker and the observer's harmonic state (autopilot/core/tone.py, eso_tone.py): pure, no sockets."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from autopilot.core.eso import Eso, EsoGains
from autopilot.core.eso_tone import current_gains, tone_axis, tone_matrix
from autopilot.core.tone import BLOCK, ToneConfig, ToneTracker
from autopilot.params.build import tone_config
from autopilot.params.controller import AdrcConfig
from autopilot.params.vehicle_file import default_vehicle

DT_S = 0.002
CFG = tone_config(AdrcConfig())  # the shipped defaults
J = default_vehicle().inertia_kg_m2
UNIT_J = (1.0, 1.0, 1.0)


def eq12(t: float, amp: float = 1.5) -> float:
    return amp * math.cos(50.0 * t) * math.sin(5.0 * t) * math.sin(0.2 * t + 0.5)


def track(signal, seconds: float, cfg: ToneConfig = CFG) -> list[float]:
    tr = ToneTracker(cfg)
    out = []
    for k in range(int(seconds / DT_S)):
        out.append(tr.update((0.0, signal(k * DT_S), 0.0), UNIT_J, DT_S)[1])  # zeta^ in rad/s^2 on J = 1
    return out


def test_an_eq12_tone_locks_at_its_carrier_within_half_a_second():
    # eq 12 in rad/s^2 on the paper vehicle's pitch, at the campaign's 0.3 N m plus a constant offset
    tones = track(lambda t: eq12(t, 0.3) / J[1] + 5.0, 3.0)
    first = next(k for k, w in enumerate(tones) if w > 0.0) * DT_S
    assert first < 0.5
    held = [w for w in tones[int(1.0 / DT_S):] if w > 0.0]
    assert len(held) > 0.95 * (len(tones) - int(1.0 / DT_S))  # the envelope's nulls do not drop it
    assert all(abs(w - 50.0) <= 2.0 for w in held)


def test_noise_and_a_lone_transient_lock_nothing():
    rng = random.Random(3)
    assert max(track(lambda t: 30.0 * rng.gauss(0.0, 1.0), 3.0)) == 0.0
    # a flip-like pulse: 0.7 s of a ramped rate error, no repetition
    assert max(track(lambda t: 200.0 * math.sin(math.pi * t / 0.7) if 0.5 < t < 1.2 else 0.0, 3.0)) == 0.0


def test_a_tone_outside_the_band_or_below_the_amplitude_is_not_modelled():
    assert max(track(lambda t: 50.0 * math.sin(2 * math.pi * 20.0 * t), 2.0)) == 0.0  # 20 Hz > FMAX 12
    assert max(track(lambda t: 0.5 * math.sin(50.0 * t), 2.0)) == 0.0  # RMS 0.35 < AMIN 2
    assert max(track(lambda t: 20.0 * math.sin(50.0 * t), 2.0, ToneConfig(False, 2.0, 12.0, 2.0))) == 0.0


def test_a_non_finite_sample_restarts_that_axis_only():
    tr = ToneTracker(CFG)
    n = int(1.5 / DT_S) // BLOCK * BLOCK
    for k in range(n):
        s = 20.0 * math.sin(50.0 * k * DT_S)
        tr.update((s, s, 0.0), UNIT_J, DT_S)
    for k in range(BLOCK):  # the tracker takes samples in blocks: a block with the NaN in it
        t = (n + k) * DT_S
        out = tr.update((math.nan if k == 0 else 20.0 * math.sin(50.0 * t), 20.0 * math.sin(50.0 * t), 0.0),
                        UNIT_J, DT_S)
    assert out[0] == 0.0 and abs(out[1] - 50.0) <= 2.0


def test_the_harmonic_model_is_the_exact_discretisation():
    w = 50.0
    m = np.zeros((4, 4))
    m[0, 1] = m[1, 2] = m[2, 3] = 1.0
    m[3, 2] = -w * w
    # expm by a fine Taylor series of the 4x4 (the exact map of the continuous model over one sample)
    expm, term = np.eye(4), np.eye(4)
    for n in range(1, 30):
        term = term @ (m * DT_S) / n
        expm = expm + term
    assert np.allclose(tone_matrix(DT_S, w), expm, rtol=0.0, atol=1e-12)
    lg = current_gains(tone_matrix(DT_S, w), math.exp(-400.0 * DT_S)).reshape(4, 1)
    c = np.zeros((1, 4))
    c[0, 0] = 1.0
    poles = np.linalg.eigvals((np.eye(4) - lg @ c) @ tone_matrix(DT_S, w))
    assert np.allclose(poles, math.exp(-400.0 * DT_S), atol=2e-3)  # a quadruple pole: eigvals spread ~1e-3


def test_the_lead_makes_up_a_first_order_lags_phase_and_gain():
    """The cancelling torque, passed through the lag it was led for, is the tone itself."""
    w, lag = 50.0, 0.025
    ax = tone_axis(DT_S, 400.0, w, 0.5 * DT_S, lag)  # half a sample: the ZOH lag acts from the next one
    # A settled sinusoid o = sin(w t): z = o (no constant), zd = w cos, zdd = -w^2 sin.
    t = np.arange(0.0, 2.0, DT_S)
    led = np.sin(w * t) + ax.k_d * w * np.cos(w * t) + ax.k_dd * (-w * w * np.sin(w * t))
    out = np.zeros_like(led)
    a = 1.0 - math.exp(-DT_S / lag)
    for k in range(1, len(t)):  # exact first-order lag of a piecewise-constant input
        out[k] = out[k - 1] + a * (led[k - 1] - out[k - 1])
    tail = slice(len(t) // 2, None)
    fit = np.linalg.lstsq(np.vstack([np.sin(w * t[tail]), np.cos(w * t[tail])]).T, out[tail], rcond=None)[0]
    assert abs(math.hypot(*fit) - 1.0) < 0.01  # unled: 1 / hypot(1, w lag) = 0.62
    assert abs(math.degrees(math.atan2(fit[1], fit[0]))) < 1.0  # unled: 51 deg late


def zeta_error(tones: tuple[float, float, float]) -> float:
    """Largest error of zeta^ against a 0.2 N m 50 rad/s tone on 0.05 N m, after 0.5 s (no torque)."""
    eso = Eso(J, EsoGains(400.0, 3, 0.0, 0.0, 0.0))
    eso.set_tones(tones)
    w, errs = 0.0, []
    for k in range(int(1.0 / DT_S)):
        t = k * DT_S
        eso.update((0.0, w, 0.0), DT_S)
        eso.push_delivered((0.0, 0.0, 0.0))
        w += DT_S * (0.2 * math.sin(50.0 * t) + 0.05) / J[1]  # the rate integrates the disturbance
        if t > 0.5:  # zeta^ is the mean over the interval this sample closes: the piecewise-constant one
            errs.append(abs(eso.zeta_hat_nm[1] - (0.2 * math.sin(50.0 * (t - 0.5 * DT_S)) + 0.05)))
    return max(errs)


def test_the_observer_with_the_tone_tracks_it_and_a_constant_closer_than_without():
    with_tone, plain = zeta_error((0.0, 50.0, 0.0)), zeta_error((0.0, 0.0, 0.0))
    assert with_tone < 0.1 * plain  # the plain third order lags the tone: 7e-3 N m against 8e-5
    assert with_tone < 1e-3  # of the tone's 0.2 N m


@pytest.mark.parametrize("order", [2, 3])
def test_tones_are_refused_without_the_third_order_and_dropped_on_reset(order):
    eso = Eso(J, EsoGains(400.0, order, 0.5, 0.0, 0.0))
    eso.set_tones((0.0, 50.0, 0.0))
    assert eso.tones_rad_s == ((0.0, 50.0, 0.0) if order == 3 else (0.0, 0.0, 0.0))
    eso.reset((0.0, 0.0, 0.0))
    assert eso.tones_rad_s == (0.0, 0.0, 0.0)
