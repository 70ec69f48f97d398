"""The in-flight inertia estimate (autopilot/core/inertia_estimate.py) and its use by ADRC: pure, no sockets."""

from __future__ import annotations

import math
import random

import pytest

from autopilot.core.adrc import AdrcGains
from autopilot.core.eso import Eso, EsoGains
from autopilot.core.frames import QUAT_IDENTITY, ZERO3
from autopilot.core.inertia_estimate import EVERY, LIMITS, InertiaEstimate
from autopilot.core.rate_control import AdrcRateController, RateInput

DT_S = 0.002
J0 = (0.00653, 0.00653, 0.010)
LAG_S = 0.025


def flip_w_d_dot(t: float) -> float:
    """The paper flip's reference acceleration: +130 rad/s^2 for 0.2 s, a 0.28 s top, -130 for 0.2 s; a flip
    every 1.5 s."""
    t = t % 1.5
    if 0.1 <= t < 0.3:
        return 130.0
    if 0.583 <= t < 0.783:
        return -130.0
    return 0.0


def fly(j_true_scale: float, seconds: float = 1.5, noise_rad_s2: float = 0.0, tone_rad_s2: float = 0.0,
        seed: int = 1) -> InertiaEstimate:
    """The observer's z as a vehicle of J_true behind first-order rotors shows it to a model of the current J^."""
    est = InertiaEstimate(J0, LAG_S)
    rng = random.Random(seed)
    accel = 0.0  # the vehicle's pitch acceleration, following w_d_dot through the rotors
    alpha = 1.0 - math.exp(-DT_S / LAG_S)
    for k in range(int(seconds / DT_S)):
        t = k * DT_S
        wdd = flip_w_d_dot(t)
        accel += alpha * (wdd - accel)
        j_model = est.j_hat[1]
        z = (1.0 - J0[1] * j_true_scale / j_model) * accel + noise_rad_s2 * rng.gauss(0.0, 1.0) \
            + tone_rad_s2 * math.cos(50.0 * t)
        if est.update((0.0, wdd, 0.0), DT_S):
            est.learn((0.0, z, 0.0))
    return est


@pytest.mark.parametrize("scale", [0.8, 1.0, 1.3, 1.43])
def test_a_flip_finds_the_pitch_inertia(scale: float) -> None:
    # One flip's two ramps weigh eight times the prior, which holds a ninth of the mismatch back; three, 24 times.
    assert fly(scale).j_hat[1] == pytest.approx(J0[1] * scale, rel=0.06)
    est = fly(scale, seconds=4.5)
    assert est.j_hat[1] == pytest.approx(J0[1] * scale, rel=0.025)
    assert est.j_hat[0] == J0[0] and est.j_hat[2] == J0[2]  # roll not excited, yaw never learnt


def test_noise_and_the_paper_disturbances_tone_move_it_little() -> None:
    # 20 rad/s^2 of white noise and a 46 rad/s^2 8 Hz tone (0.3 N m on J_yy): the flip's two ramps average them
    for seed in (1, 2, 3):
        est = fly(1.2, noise_rad_s2=20.0, tone_rad_s2=46.0, seed=seed)
        assert est.j_hat[1] == pytest.approx(J0[1] * 1.2, rel=0.08)


def test_hover_teaches_nothing_and_keeps_what_a_flip_taught() -> None:
    est = fly(1.3)
    taught = est.j_hat
    assert taught[1] > 1.2 * J0[1]
    rng = random.Random(4)
    for _ in range(5000):  # 10 s of hover: small w_d_dot, a noisy z
        if est.update((rng.gauss(0, 2.0), rng.gauss(0, 2.0), 0.0), DT_S):
            est.learn((rng.gauss(0, 30.0), rng.gauss(0, 30.0), 0.0))
    assert est.j_hat == taught


def test_non_finite_input_and_absurd_mismatch_are_refused_or_clamped() -> None:
    est = InertiaEstimate(J0, LAG_S)
    informative = 0
    for _ in range(200):
        if est.update((200.0, 200.0, 0.0), DT_S):
            informative += 1
            est.learn((math.nan, math.inf, 0.0))
    assert informative > 190 // EVERY and est.j_hat == J0  # one sample in EVERY is taken
    for _ in range(2000):  # z says J is 100x the model: clamped to the limit
        est.update((0.0, 200.0, 0.0), DT_S)
        est.learn((0.0, -99.0 * 200.0, 0.0))
    assert est.j_hat[1] == pytest.approx(LIMITS[1] * J0[1])


def test_a_new_inertia_keeps_the_observers_acceleration_estimate() -> None:
    eso = Eso(J0, EsoGains(400.0, 3, 0.5))
    for _ in range(50):
        eso.push_delivered((0.05, 0.1, 0.0))
        eso.update((0.0, 0.01, 0.0), DT_S)
    before = [t / j + z for t, j, z in zip((0.05, 0.1, 0.0), J0, eso.zeta_hat_rad_s2, strict=True)]
    j_new = (J0[0] * 1.2, J0[1] * 0.9, J0[2])
    eso.set_inertia(j_new)
    after = [t / j + z for t, j, z in zip((0.05, 0.1, 0.0), j_new, eso.zeta_hat_rad_s2, strict=True)]
    assert after == pytest.approx(before, rel=1e-12, abs=1e-12)


def controller(on: bool) -> AdrcRateController:
    return AdrcRateController(J0, (1.0, 1.0, 0.2), AdrcGains(60.0, 25.0, 500.0), EsoGains(400.0, 3, 0.5),
                              inertia_lag_s=LAG_S if on else None)


def flip_input(t: float, measured: bool) -> RateInput:
    return RateInput(QUAT_IDENTITY, ZERO3, QUAT_IDENTITY, ZERO3, (0.0, flip_w_d_dot(t), 0.0), measured)


def drive(c: AdrcRateController, measured: bool) -> None:
    """A flip's reference; the torque in is a fifth more than the vehicle, which does not turn, shows: z says J is
    about 1.2 x the model's."""
    for k in range(500):
        c.update(flip_input(k * DT_S, measured), DT_S)
        c.push_delivered(ZERO3, (0.0, 0.2 * flip_w_d_dot(k * DT_S) * J0[1], 0.0))


def test_adrc_learns_only_from_measured_torque_and_forgets_when_turned_off() -> None:
    c = controller(True)
    drive(c, measured=False)  # the motor model alone: its error is not J's
    assert c.inertia_kg_m2 == J0
    drive(c, measured=True)
    learnt = c.inertia_kg_m2
    assert learnt[1] > 1.05 * J0[1] and learnt[0] == J0[0]
    c.set_gains(c.gains, c.eso.gains, None, LAG_S)  # still on: kept
    assert c.inertia_kg_m2 == learnt
    c.set_gains(c.gains, c.eso.gains, None, None)  # ADRC_J_EST 0: the configured J, in the law and the observer
    assert c.inertia_kg_m2 == J0 and c.inertia_est is None
    assert c.eso.zeta_hat_nm[1] == pytest.approx(c.eso.zeta_hat_rad_s2[1] * J0[1], rel=1e-12)
    assert controller(False).inertia_est is None
