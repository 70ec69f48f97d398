"""ESC telemetry as bidirectional DShot reports it (sitl/plant/esc_telemetry.py): quantisation, delay, noise.

Figures worked by hand: rpm = Omega 60 / (2 pi) = 9.549297 Omega. With 14
poles (7 pole pairs) the ESC sends its electrical period 60e6 / (7 rpm) us,
truncated to whole us and right-shifted until it fits 9 bits; the flight
controller reads eRPM / 100 = (600000 + p / 2) // p of the shifted-back
period p and divides eRPM by 7.
"""

from __future__ import annotations

import dataclasses
import statistics

import pytest

from autopilot.params.vehicle_file import default_vehicle
from sitl.plant.esc_telemetry import RPM_PER_RAD_S, EscTelemetry, dshot_rpm

OFF = default_vehicle().esc_telemetry
DT_S = 0.002


def telemetry(seed: int = 1, **spec: float) -> EscTelemetry:
    return EscTelemetry(dataclasses.replace(OFF, enabled=True, **spec), seed)


def test_the_default_vehicle_has_no_esc_telemetry():
    assert not OFF.enabled and OFF.rpm_noise == 0.0 and OFF.delay_s == 0.0 and OFF.motor_poles == 0


def test_dshot_quantises_the_rpm_through_its_period_code():
    """Hover, 562.742 rad/s = 5373.79 rpm = 37616.6 eRPM: period 1595.04 -> 1595 us, shifted twice to
    398 (9 bits), read back as 398 * 4 = 1592 us -> (600000 + 796) // 1592 = 377 -> 37700 / 7 = 5385.71 rpm.
    1000 rpm: 8571 us -> 267 << 5 = 8544 us -> 70 -> 1000.00 rpm exactly. 20000 rpm: 428 us (fits) ->
    1402 -> 20028.57 rpm. 132 rpm: 64935 us -> 507 << 7 = 64896 us -> 9 -> 128.57 rpm; 130 rpm:
    65934 us is past the longest code (511 << 7 = 65408 us) and reads as stopped, 0."""
    assert 562.7424477503008 * RPM_PER_RAD_S == pytest.approx(5373.79, abs=0.01)
    assert dshot_rpm(5373.79, 7) == pytest.approx(37700 / 7)
    assert dshot_rpm(1000.0, 7) == 1000.0
    assert dshot_rpm(20000.0, 7) == pytest.approx(140200 / 7)
    assert dshot_rpm(132.0, 7) == pytest.approx(900 / 7)
    assert dshot_rpm(130.0, 7) == 0.0 and dshot_rpm(0.0, 7) == 0.0


def test_a_report_is_the_rotor_speed_delay_s_ago():
    """Speeds ramp as 100 + 1000 t rad/s (rotor 2: twice that); recorded every 2 ms, reported with a 5 ms
    delay (2.5 steps, between two records): at t = 0.1 s the report is the speed at 0.095 s,
    195 rad/s = 1862.11 -> 1862 rpm (rotor 2: 390 rad/s = 3724.23 -> 3724 rpm). Before the history
    reaches back far enough the first record stands in: at t = 0 it is 100 rad/s = 954.93 -> 955 rpm
    (rotor 2: 1909.86 -> 1910)."""
    esc = telemetry(delay_s=0.005)
    reports = {}
    for k in range(51):
        t = k * DT_S
        w = 100.0 + 1000.0 * t
        esc.record(t, (w, 2.0 * w, 0.0, w))
        reports[k] = esc.report(t)
    assert reports[0] == (955, 1910, 0, 955) and reports[1] == (955, 1910, 0, 955)  # 0.002 - 0.005 < 0
    assert reports[50] == (1862, 3724, 0, 1862)


def test_reports_have_the_configured_noise_from_their_own_seed():
    """20 rpm of noise on a constant 5000 rpm: over 4000 reports the mean error is within 4 sigma / sqrt(n)
    = 1.3 rpm of 0 and the standard deviation within 5 % of 20 (its own standard error is 1.1 %); the
    same seed gives the same reports, another seed others."""
    w = 5000.0 / RPM_PER_RAD_S

    def reports(seed: int) -> list[int]:
        esc = telemetry(seed, rpm_noise=20.0)
        out = []
        for k in range(1000):
            esc.record(k * DT_S, (w, w, w, w))
            out.extend(esc.report(k * DT_S))
        return out

    errors = [r - 5000 for r in reports(3)]
    assert abs(statistics.fmean(errors)) < 1.3
    assert statistics.pstdev(errors) == pytest.approx(20.0, rel=0.05)
    assert reports(3) == reports(3) and reports(4) != reports(3)


def test_a_stopped_rotor_reports_zero_whatever_the_noise():
    esc = telemetry(rpm_noise=50.0, motor_poles=14)
    esc.record(0.0, (0.0, 0.0, 0.0, 0.0))
    assert [esc.report(0.0) for _ in range(20)] == [(0, 0, 0, 0)] * 20


def test_an_odd_pole_count_is_refused():
    with pytest.raises(ValueError, match="motor_poles"):
        telemetry(motor_poles=13)
