"""Attitude and vertical estimation from IMU and baro (autopilot/core/estimator.py)."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given

from autopilot.core.estimator import Estimator
from autopilot.core.frames import (
    QUAT_IDENTITY,
    q_angle_rad,
    q_error,
    q_exp,
    q_from_euler,
    q_mul,
    q_rotate_inv,
    q_to_euler,
    tilt_rad,
)
from autopilot.params.build import estimator_gains

from core_helpers import HEAVY_PROPERTY, unit_quats, vec3

G = 9.81
GAINS = estimator_gains(G)  # the flight defaults: 0.2 1/s tilt correction after a 1 s fade-in
DT_S = 0.002
LEVEL_ACCEL = (0.0, 0.0, -G)  # specific force at rest, level (FRD)
FREE_FALL = (0.0, 0.0, 0.0)
ANGLE_TOL_RAD = 1e-9
TILT_FROM_ACCEL_TOL_RAD = 1e-9


def accel_at_rest(q) -> tuple[float, float, float]:
    """What an accelerometer reads at rest with attitude q: -g (down) seen in the body."""
    return q_rotate_inv(q, (0.0, 0.0, -G))


@HEAVY_PROPERTY
@given(unit_quats, vec3(-20.0, 20.0).filter(lambda w: math.sqrt(sum(c * c for c in w)) > 1.5))
def test_exact_gyro_of_a_constant_rotation_integrates_exactly(q0, w):
    est = Estimator(GAINS)
    est.reset_attitude(q0)
    n = 500
    for _ in range(n):
        est.update(w, FREE_FALL, None, DT_S)  # |w| above the rate gate and |a| = 0: no accel correction
    t = n * DT_S
    assert q_angle_rad(q_error(q_mul(q0, q_exp((w[0] * t, w[1] * t, w[2] * t))), est.q)) < ANGLE_TOL_RAD


def test_level_accel_at_rest_keeps_a_level_estimate_level():
    est = Estimator(GAINS)
    for _ in range(round(10.0 / DT_S)):
        est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, 0.0, DT_S)
    assert est.accel_trusted
    assert tilt_rad(est.q) < ANGLE_TOL_RAD


def test_level_accel_at_rest_pulls_a_tilted_estimate_back_to_level():
    est = Estimator(GAINS)  # default gains: 0.2 1/s after a 1 s fade-in, the bias integral within 1 deg
    est.reset_attitude(q_from_euler(math.radians(10.0), 0.0, 0.3))
    for _ in range(round(45.0 / DT_S)):  # (the integral's slow tail: 0.11 deg left after 30 s)
        est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, None, DT_S)
    assert tilt_rad(est.q) < math.radians(0.1)
    assert q_to_euler(est.q)[2] == pytest.approx(0.3, abs=1e-3)  # tilt correction leaves yaw alone


@pytest.mark.parametrize("roll_deg, pitch_deg", [(20.0, -15.0), (-35.0, 10.0), (0.0, 60.0), (150.0, 0.0)])
def test_tilted_start_is_recognised_from_the_first_accel_sample(roll_deg, pitch_deg):
    # The first sample of the alignment window: the mean of one sample.
    truth = q_from_euler(math.radians(roll_deg), math.radians(pitch_deg), 0.0)
    est = Estimator(GAINS)
    est.update((0.0, 0.0, 0.0), accel_at_rest(truth), None, DT_S)
    assert q_angle_rad(q_error(truth, est.q)) < TILT_FROM_ACCEL_TOL_RAD


def test_first_sample_in_free_fall_keeps_the_default_attitude():
    est = Estimator(GAINS)
    est.update((0.0, 0.0, 0.0), (0.1, 0.0, 0.0), None, DT_S)
    assert est.q == QUAT_IDENTITY


@pytest.mark.parametrize("accel_g", [0.2, 0.5, 1.5, 2.0])
def test_accel_correction_is_gated_off_when_its_magnitude_is_far_from_g(accel_g):
    est = Estimator(GAINS)
    est.reset_attitude(QUAT_IDENTITY)
    wrong_way = q_from_euler(math.radians(30.0), 0.0, 0.0)  # points 30 deg away: would tilt the estimate
    a = tuple(accel_g * c for c in accel_at_rest(wrong_way))
    for _ in range(round(2.0 / DT_S)):
        est.update((0.0, 0.0, 0.0), a, None, DT_S)
        assert not est.accel_trusted
    assert est.q == QUAT_IDENTITY


def test_accel_correction_is_gated_off_at_high_body_rate():
    w = (0.0, 0.0, 2.0)  # above the 1 rad/s gate; the rotation is about the accel direction
    est = Estimator(GAINS)
    est.reset_attitude(QUAT_IDENTITY)
    est.update(w, accel_at_rest(q_from_euler(math.radians(30.0), 0.0, 0.0)), None, DT_S)
    assert not est.accel_trusted
    assert q_angle_rad(q_error(q_exp((0.0, 0.0, 2.0 * DT_S)), est.q)) < ANGLE_TOL_RAD


def test_accel_correction_fades_in_after_the_gate_reopens():
    est = Estimator(dataclasses.replace(GAINS, accel_fade_in_s=1.0))
    est.reset_attitude(q_from_euler(math.radians(10.0), 0.0, 0.0))
    for _ in range(2):  # in flight the correction takes every other sample, for two
        est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, None, DT_S)
    first = abs(math.radians(10.0) - tilt_rad(est.q))
    for _ in range(round(1.0 / DT_S)):
        est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, None, DT_S)
    before = tilt_rad(est.q)
    for _ in range(2):
        est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, None, DT_S)
    full = abs(before - tilt_rad(est.q))
    # Two samples in, the correction is a small fraction of its full strength (whatever its sign).
    assert 0.0 < first < 0.01 * full


def test_vertical_channel_tracks_the_barometer_at_rest():
    est = Estimator(GAINS)
    for _ in range(round(5.0 / DT_S)):
        est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, 12.0, DT_S)
    assert est.z_m == pytest.approx(-12.0, abs=1e-6)  # NED: 12 m up is z = -12
    assert est.vz_m_s == pytest.approx(0.0, abs=1e-6)


def test_vertical_channel_integrates_free_fall_between_baro_samples():
    est = Estimator(GAINS)
    est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, 50.0, DT_S)
    n = 250
    for _ in range(n):
        est.update((0.0, 0.0, 0.0), FREE_FALL, None, DT_S)
    t = n * DT_S
    assert est.vz_m_s == pytest.approx(G * t, rel=1e-9)
    assert est.z_m == pytest.approx(-50.0 + 0.5 * G * t * t, rel=1e-9)
