"""The simulated IMU chip's low-pass, decimation (aliasing) and range (sitl/plant/imu.py, imu_filter.py).

The chip filter is a second-order Butterworth discretised by the bilinear
transform at the internal rate fs: K = tan(pi fc / fs) and
|H(f)| = 1 / sqrt(1 + (tan(pi f / fs) / K)^4). Each figure below is that
formula (or the filter's textbook coefficients) worked by hand.
"""

from __future__ import annotations

import cmath
import dataclasses
import math

import pytest

from autopilot.params.vehicle_file import default_vehicle
from sitl.plant import dynamics as plant
from sitl.plant.imu import ImuChip
from sitl.plant.imu_filter import ChipLowPass
from sitl.plant.sensors import SensorModel
from sitl.plant.state import model_for

DT_S = 0.002  # 500 Hz output
FS_HZ = 8000.0  # internal rate: 16 internal samples per output sample
QUIET = default_vehicle()
OFF = QUIET.imu
TONE_HZ = FS_HZ / 3.0  # 2666.67 Hz: tan(pi f / fs) = tan(pi / 3) = sqrt(3)
ALIAS_HZ = TONE_HZ - 5 * 500.0  # 166.67 Hz: folded into the 0-250 Hz band, a period of exactly 3 samples


def hovering_at(omega: float, **imu: float) -> object:
    """The default vehicle with k_f chosen so that it hovers at ``omega``: its vibration amplitude at
    ``omega`` is then the spec's, exactly (r = 1)."""
    v = QUIET
    k_f = v.mass_kg * v.gravity_m_s2 / (4.0 * omega * omega)
    return dataclasses.replace(v, thrust_coef_n_s2=k_f, rotor_speed_max_rad_s=2.0 * omega,
                               imu=dataclasses.replace(OFF, **imu))


def accel_x_of_rotor_1(vehicle, n: int) -> list[float]:
    omega = math.sqrt(vehicle.mass_kg * vehicle.gravity_m_s2 / (4.0 * vehicle.thrust_coef_n_s2))
    model = SensorModel(vehicle.noise, 2)
    state = dataclasses.replace(plant.hover_state(vehicle, 10.0), rotor_speed_rad_s=(omega, 0.0, 0.0, 0.0))
    return [model.sample(vehicle, state, DT_S).accel_m_s2[0] for _ in range(n)]


def amplitude_at(xs: list[float], f_hz: float) -> float:
    return abs(sum(x * cmath.exp(-2j * math.pi * f_hz * k * DT_S) for k, x in enumerate(xs))) * 2.0 / len(xs)


def test_a_tone_above_nyquist_folds_onto_its_alias_attenuated_by_the_filter_gain():
    """A 2666.67 Hz rotor tone of 1 m/s^2, internal 8 kHz, output 500 Hz. With fc = 2000 Hz (K = tan(pi/4)
    = 1) the gain is 1 / sqrt(1 + sqrt(3)^4) = 1 / sqrt(10) = 0.316228, and the output is a 166.67 Hz
    sinusoid (2666.67 - 5 * 500): it repeats every 3 samples and the DFT at 166.67 Hz over 300 samples
    (100 whole periods) is 0.316228. With fc = 500 Hz (K = tan(pi/16) = 0.198912) the ratio is
    1.732051 / 0.198912 = 8.707607, so the gain is 1 / sqrt(1 + 8.707607^4) = 1 / sqrt(5750.04) = 0.013188:
    the low-pass has all but removed it. Without a filter the alias keeps the whole 1 m/s^2."""
    omega = 2.0 * math.pi * TONE_HZ
    for lpf_hz, gain in ((2000.0, 1.0 / math.sqrt(10.0)), (500.0, 0.013188), (0.0, 1.0)):
        v = hovering_at(omega, vibration_accel_m_s2=1.0, lpf_hz=lpf_hz, internal_rate_hz=FS_HZ)
        xs = accel_x_of_rotor_1(v, 300)
        assert xs[3:] == pytest.approx(xs[:-3], abs=1e-9)  # period 3 samples: 166.67 Hz
        assert amplitude_at(xs, ALIAS_HZ) == pytest.approx(gain, rel=1e-4)
        assert max(abs(x) for x in xs) == pytest.approx(gain, rel=0.2)  # 3 samples a period: peaks near


def reference_chip(truth: list[float], phi0: float, omega: float, fc: float, n: int, amp: float) -> list[float]:
    """The chip sample by sample: the textbook biquad at n x 500 Hz on the truth (a straight line between
    output samples) plus amp cos(phi0 + omega t), read every n-th sample; at rest on the first truth."""
    k = math.tan(math.pi * fc / (n * 500.0))
    norm = 1.0 / (1.0 + math.sqrt(2.0) * k + k * k)
    b0, b1, b2 = k * k * norm, 2.0 * k * k * norm, k * k * norm
    a1, a2 = 2.0 * (k * k - 1.0) * norm, (1.0 - math.sqrt(2.0) * k + k * k) * norm
    s1, s2 = (1.0 - b0) * truth[0], (b2 - a2) * truth[0]
    out = [truth[0] + amp * math.cos(phi0)]
    for i in range(1, len(truth)):
        for j in range(1, n + 1):
            t = (i - 1 + j / n) * DT_S
            u = truth[i - 1] + (truth[i] - truth[i - 1]) * j / n + amp * math.cos(phi0 + omega * t)
            y = b0 * u + s1
            s1, s2 = b1 * u - a1 * y + s2, b2 * u - a2 * y
        out.append(y)
    return out


def test_the_chip_equals_its_filter_run_sample_by_sample_at_the_internal_rate():
    """A slow truth (3 sin(2 pi 5 t) m/s^2 on x) plus rotor 1's 89.6 Hz tone at hover, fc 258 Hz at 8 kHz:
    once the reference's start-up transient has died (a time constant sqrt2 / (2 pi 258) = 0.87 ms;
    after 20 ms it is below 1e-9), the chip's output equals the reference's."""
    v = dataclasses.replace(QUIET, imu=dataclasses.replace(OFF, vibration_accel_m_s2=2.0, lpf_hz=258.0,
                                                          internal_rate_hz=FS_HZ))
    omega = math.sqrt(v.mass_kg * v.gravity_m_s2 / (4.0 * v.thrust_coef_n_s2))
    chip = ImuChip(v.imu, model_for(v), 4)
    assert chip.vibration is not None
    phi0 = chip.vibration.phase[0]
    truth = [3.0 * math.sin(2.0 * math.pi * 5.0 * k * DT_S) for k in range(200)]
    speeds = (omega, 0.0, 0.0, 0.0)
    got = [chip.measure((0.0, 0.0, 0.0), (x, 0.0, -9.81), speeds, DT_S)[1][0] for x in truth]
    want = reference_chip(truth, phi0, omega, 258.0, 16, 2.0)
    assert got[10:] == pytest.approx(want[10:], abs=1e-9)
    assert chip.internal_rate_hz == FS_HZ


def test_the_low_pass_delays_a_ramp_by_its_group_delay():
    """A gyro ramp of 100 rad/s^2 through fc 258 Hz at 8 kHz lags by the filter's group delay at DC,
    sqrt2 / (2 fs K) with K = tan(pi 258 / 8000) = 0.1016645: 1.414214 / (16000 * 0.1016645) = 0.869412 ms,
    so the reading is 100 * 0.000869412 = 0.0869412 rad/s below the truth once the start has settled."""
    v = dataclasses.replace(QUIET, imu=dataclasses.replace(OFF, lpf_hz=258.0, internal_rate_hz=FS_HZ))
    model = SensorModel(v.noise, 0)
    hover = plant.hover_state(v, 10.0)
    lag = []
    for k in range(60):
        w = 100.0 * k * DT_S
        lag.append(w - model.sample(v, dataclasses.replace(hover, rate_rad_s=(w, 0.0, 0.0)), DT_S).gyro_rad_s[0])
    assert lag[0] == 0.0  # at rest on the first sample
    assert lag[30:] == pytest.approx([0.0869412] * 30, rel=1e-6)


def test_readings_clip_at_the_full_scale():
    """+-2000 deg/s = 2000 pi / 180 = 34.9066 rad/s and +-16 g = 16 * 9.80665 = 156.9064 m/s^2. A 40 rad/s
    roll and -40 rad/s pitch read +-34.9066, a 10 rad/s yaw reads 10; four rotors at 2500 rad/s give
    -4 * 8e-6 * 2500^2 / 1.033 = -193.611 m/s^2 on z, which reads -156.9064; noise does not get past."""
    gyro_max, accel_max = math.radians(2000.0), 16.0 * 9.80665
    noisy = dataclasses.replace(QUIET.noise, gyro_noise_rad_s=0.5, accel_noise_m_s2=1.0)
    v = dataclasses.replace(QUIET, noise=noisy, imu=dataclasses.replace(OFF, gyro_range_rad_s=gyro_max,
                                                                       accel_range_m_s2=accel_max))
    state = dataclasses.replace(plant.hover_state(v, 10.0), rate_rad_s=(40.0, -40.0, 10.0),
                                rotor_speed_rad_s=(2500.0,) * 4)
    assert plant.specific_force_body_m_s2(v, state)[2] == pytest.approx(-193.611, abs=1e-3)
    model = SensorModel(noisy, 3)
    for _ in range(50):
        s = model.sample(v, state, DT_S)
        assert s.gyro_rad_s[:2] == (gyro_max, -gyro_max) and abs(s.gyro_rad_s[2] - 10.0) < 5.0
        assert s.accel_m_s2[2] == -accel_max and abs(s.accel_m_s2[0]) < 10.0
    assert gyro_max == pytest.approx(34.9066, abs=1e-4) and accel_max == pytest.approx(156.9064, abs=1e-4)


def test_a_cutoff_at_or_above_half_the_internal_rate_is_refused():
    with pytest.raises(ValueError, match="lpf_hz"):
        ChipLowPass(4000.0, 8000.0, 16)
    v = dataclasses.replace(QUIET, imu=dataclasses.replace(OFF, lpf_hz=300.0))  # at the 500 Hz output rate
    with pytest.raises(ValueError, match="lpf_hz"):
        SensorModel(v.noise, 0).sample(v, plant.hover_state(v, 10.0), DT_S)


def test_the_internal_rate_is_a_whole_multiple_of_the_output_rate():
    """7000 Hz at 500 Hz is 14 samples a step; 7900 Hz rounds to 16 (8000 Hz); below the output rate, 1."""
    for asked, runs in ((7000.0, 7000.0), (7900.0, 8000.0), (100.0, 500.0)):
        v = dataclasses.replace(QUIET, imu=dataclasses.replace(OFF, lpf_hz=100.0, internal_rate_hz=asked))
        chip = ImuChip(v.imu, model_for(v), 0)
        chip.measure((0.0, 0.0, 0.0), (0.0, 0.0, -9.81), (0.0,) * 4, DT_S)
        assert chip.internal_rate_hz == pytest.approx(runs)
