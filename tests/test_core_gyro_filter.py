"""The rate loop's gyro filters (autopilot/core/gyro_filter.py) against worked values: pure, no sockets."""

from __future__ import annotations

import math

import pytest

from autopilot.core.gyro_filter import GyroFilter, GyroFilterConfig, lowpass_coefficients, lowpass_delay_s

FS = 500.0
DT = 1.0 / FS


def tone_gain(f: GyroFilter, freq_hz: float, rotors: tuple[float, float, float, float] | None = None,
              n: int = 3000) -> float:
    """Steady-state amplitude ratio of a sine through the filter (the last 1000 samples' peak)."""
    # RMS ratio: a sampled sine's peaks miss its crest, its RMS over whole periods does not.
    sx = sy = 0.0
    for k in range(n):
        if rotors is not None:
            f.set_rotor_speeds(rotors)
        x = math.sin(2.0 * math.pi * freq_hz * k * DT)
        y = f.gyro((x, 0.0, 0.0), DT)[0]
        if k >= n - 1000:
            sx += x * x
            sy += y * y
    return math.sqrt(sy / sx)


def test_lowpass_is_px4s_butterworth_unit_at_dc_and_3db_at_cutoff() -> None:
    b0, b1, b2, a1, a2 = lowpass_coefficients(25.0, FS)
    assert (b0 + b1 + b2) / (1.0 + a1 + a2) == pytest.approx(1.0, abs=1e-12)
    f = GyroFilter(GyroFilterConfig(25.0, 0.0, 20.0, 0, 15.0, 80.0))
    # Bilinear with prewarp: |H| = 1 / sqrt(1 + (tan(pi f / fs) / tan(pi fc / fs))^4), 1/sqrt(2) at the
    # cutoff; a 90 Hz rotor tone is down to 0.0622.
    assert tone_gain(f, 25.0) == pytest.approx(1.0 / math.sqrt(2.0), abs=0.005)
    f.reset()
    ratio = math.tan(math.pi * 90.0 / FS) / math.tan(math.pi * 25.0 / FS)
    assert tone_gain(f, 90.0) == pytest.approx(1.0 / math.sqrt(1.0 + ratio ** 4), rel=0.02)


def test_lowpass_delay_is_the_analogue_sqrt2_over_2pi_fc_and_a_ramp_lags_by_it() -> None:
    d = lowpass_delay_s(25.0, FS)
    assert d == pytest.approx(math.sqrt(2.0) / (2.0 * math.pi * 25.0), rel=0.03)  # 9.0 ms
    f = GyroFilter(GyroFilterConfig(25.0, 0.0, 20.0, 0, 15.0, 80.0))
    for k in range(400):
        y = f.gyro((100.0 * k * DT, 0.0, 0.0), DT)[0]
    assert 100.0 * 399 * DT - y == pytest.approx(100.0 * d, rel=1e-6)  # a 100 rad/s^2 ramp lags 100 d


def test_rotor_notch_removes_the_rotor_tone_and_its_alias_and_is_off_below_the_least_frequency() -> None:
    cfg = GyroFilterConfig(0.0, 0.0, 20.0, 1, 15.0, 80.0)
    w_hover = 2.0 * math.pi * 90.0  # a rotor at 90 Hz
    assert tone_gain(GyroFilter(cfg), 90.0, (w_hover,) * 4) < 0.01
    # A rotor at 330 Hz (above Nyquist) lands at 170 Hz in a 500 Hz gyro: its notch sits there too.
    assert tone_gain(GyroFilter(cfg), 170.0, (2.0 * math.pi * 330.0,) * 4) < 0.01
    # A 50 Hz rotor (below IMU_GYRO_DNF_MIN 80 Hz): no notch, the tone passes.
    assert tone_gain(GyroFilter(cfg), 50.0, (2.0 * math.pi * 50.0,) * 4) == pytest.approx(1.0, abs=0.01)


def test_a_notch_turned_on_again_starts_from_the_signal_of_then() -> None:
    f = GyroFilter(GyroFilterConfig(0.0, 0.0, 20.0, 1, 15.0, 80.0))
    for _ in range(200):
        f.set_rotor_speeds((2.0 * math.pi * 120.0,) * 4)
        f.gyro((5.0, 0.0, 0.0), DT)
    for _ in range(200):  # rotors slow below the least frequency: off, while the rate moves to 20 rad/s
        f.set_rotor_speeds((2.0 * math.pi * 40.0,) * 4)
        f.gyro((20.0, 0.0, 0.0), DT)
    f.set_rotor_speeds((2.0 * math.pi * 120.0,) * 4)
    assert f.gyro((20.0, 0.0, 0.0), DT)[0] == pytest.approx(20.0, abs=1e-9)


def test_static_notch_and_primed_start() -> None:
    f = GyroFilter(GyroFilterConfig(0.0, 100.0, 20.0, 0, 15.0, 80.0))
    assert tone_gain(f, 100.0) < 0.01
    f = GyroFilter(GyroFilterConfig(25.0, 100.0, 20.0, 1, 15.0, 80.0))
    f.reset((1.0, -2.0, 3.0))
    assert f.gyro((1.0, -2.0, 3.0), DT) == pytest.approx((1.0, -2.0, 3.0), abs=1e-12)
    assert f.torque((0.0, 0.0, 0.0)) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
