"""The vertical channel's height sources and health: baro first, HIL_GPS altitude without one, the
innovation gate and its reset, the zero-velocity update at rest (autopilot/core/estimator.py)."""

from __future__ import annotations

import pytest

from autopilot.core.estimator import Estimator
from autopilot.core.height_fusion import HEIGHT_GATE_M, HEIGHT_REJECT_S, HEIGHT_TIMEOUT_S
from autopilot.params.build import estimator_gains

G = 9.81
DT_S = 0.004  # RotorPy's bridge at 250 Hz
GPS_EVERY = 25  # 10 Hz
LEVEL = (0.0, 0.0, -G)
ZERO = (0.0, 0.0, 0.0)
# An accelerometer that reads 0.05 m/s^2 too little: integrated alone, a vertical speed walking away
# at 0.05 m/s per second, 2.5 m after 10 s.
BIASED = (0.0, 0.0, -G + 0.05)


def fly(est: Estimator, seconds: float, accel=LEVEL, baro=None, gps=None, motors_off: bool = False) -> None:
    for k in range(round(seconds / DT_S)):
        fix = gps if gps is not None and k % GPS_EVERY == 0 else None
        est.update(ZERO, accel, baro, DT_S, motors_off, gps_alt_m=fix)


def test_gps_altitude_holds_the_vertical_channel_without_a_barometer():
    est = Estimator(estimator_gains(G))
    fly(est, 20.0, accel=BIASED, gps=12.0)
    assert est.height_valid
    assert est.z_m == pytest.approx(-12.0, abs=0.05)  # NED: 12 m up
    # The complementary filter leaves a constant accelerometer bias b as a steady vertical speed error of
    # k_pos b / k_vel (0.05 m/s here), as it does with the barometer; unbounded without a height source.
    assert est.vz_m_s == pytest.approx(0.0, abs=0.1)


def test_without_any_height_source_the_estimate_is_not_valid():
    est = Estimator(estimator_gains(G))
    fly(est, 0.5, baro=3.0)
    assert est.height_valid
    fly(est, HEIGHT_TIMEOUT_S + DT_S)
    assert not est.height_valid


def test_the_barometer_wins_over_gps_while_it_arrives():
    est = Estimator(estimator_gains(G))
    fly(est, 10.0, baro=5.0, gps=7.0)
    assert est.z_m == pytest.approx(-5.0, abs=1e-3)


def test_a_vertical_estimate_far_from_its_measurement_is_reset_to_it_after_the_reject_time():
    est = Estimator(estimator_gains(G))
    fly(est, 1.0, gps=0.0)
    est.reset_vertical(-(HEIGHT_GATE_M + 3.0), 0.0)  # the estimate off by 5 m (a runaway)
    fly(est, HEIGHT_REJECT_S - 0.2, gps=0.0)
    assert est.height.resets == 0 and est.z_m < -HEIGHT_GATE_M  # rejected, not fused: not dragged either
    for _ in range(4 * GPS_EVERY):  # 0.4 s more; the reset step's innovation is what the commander reports
        est.update(ZERO, LEVEL, None, DT_S, False, gps_alt_m=0.0)
        if est.height.resets:
            # measured 0 m, the estimate 5 m up
            assert est.height.last_innovation_m == pytest.approx(-(HEIGHT_GATE_M + 3.0), abs=0.1)
            break
    assert est.height.resets == 1
    assert est.z_m == pytest.approx(0.0, abs=0.05)


def test_at_rest_with_the_motors_off_the_vertical_speed_does_not_run_away_without_a_height_source():
    est = Estimator(estimator_gains(G))
    fly(est, 30.0, accel=BIASED, motors_off=True)
    assert abs(est.vz_m_s) < 0.02  # integrated alone: 1.5 m/s
    assert abs(est.z_m) < 0.5  # and 22 m
