"""Behaviour of the simulated IMU, magnetometer and barometer (sitl/plant/sensors.py)."""

from __future__ import annotations

import dataclasses
import math
import statistics

import numpy as np
import pytest

from autopilot.core.atmosphere import isa_altitude_m, isa_pressure_hpa
from autopilot.core.frames import q_from_euler
from autopilot.core.vehicle import SensorNoise, Vehicle
from autopilot.daemon.sim_link import ABS_PRESSURE_BIT, baro_altitude_m
from autopilot.mavlink import codec
from autopilot.params.vehicle_file import default_vehicle
from sitl.plant import dynamics as plant
from sitl.plant.sensors import EARTH_FIELD_NED_GAUSS, ImuSample, Normals, SensorModel
from sitl.plant.state import PlantState

DT_S = 0.002
QUIET = default_vehicle()
NOISY = dataclasses.replace(QUIET, noise=SensorNoise(gyro_noise_rad_s=0.003, gyro_bias_walk_rad_s2=0.0005,
                                                     accel_noise_m_s2=0.05, accel_bias_walk_m_s3=0.002,
                                                     baro_noise_m=0.05))
WHITE_ONLY = dataclasses.replace(QUIET, noise=dataclasses.replace(QUIET.noise, gyro_noise_rad_s=0.003,
                                                                   accel_noise_m_s2=0.05, baro_noise_m=0.05))


def spinning_hover() -> PlantState:
    return dataclasses.replace(plant.hover_state(QUIET, 12.0, q_from_euler(0.2, -0.1, 0.7)),
                               rate_rad_s=(0.3, -1.2, 2.5))


def samples(vehicle: Vehicle, seed: int, n: int, state=None) -> list[ImuSample]:
    model = SensorModel(vehicle.noise, seed)
    state = state or spinning_hover()
    return [model.sample(vehicle, state, DT_S) for _ in range(n)]


def test_same_seed_gives_identical_samples():
    assert samples(NOISY, 42, 200) == samples(NOISY, 42, 200)


def test_different_seeds_give_different_samples():
    assert samples(NOISY, 1, 5) != samples(NOISY, 2, 5)


def test_zero_noise_returns_the_truth_exactly():
    state = spinning_hover()
    (s,) = samples(QUIET, 3, 1, state)
    assert s.gyro_rad_s == state.rate_rad_s
    assert s.accel_m_s2 == plant.specific_force_body_m_s2(QUIET, state)
    assert s.baro_alt_m == 12.0
    assert s.pressure_hpa == isa_pressure_hpa(12.0)


def test_accelerometer_reads_minus_g_level_on_the_ground():
    (s,) = samples(QUIET, 0, 1, plant.ground_state(QUIET))
    assert s.accel_m_s2 == pytest.approx((0.0, 0.0, -QUIET.gravity_m_s2))
    assert s.baro_alt_m == 0.0
    assert s.pressure_hpa == pytest.approx(1013.25)
    assert s.temperature_c == pytest.approx(15.0)


def test_magnetometer_reads_the_earth_field_in_the_body_frame():
    level = plant.hover_state(QUIET, 5.0)
    facing_east = plant.hover_state(QUIET, 5.0, q_from_euler(0.0, 0.0, math.pi / 2))
    (s_level,) = samples(QUIET, 0, 1, level)
    (s_east,) = samples(QUIET, 0, 1, facing_east)
    assert s_level.mag_gauss == pytest.approx(EARTH_FIELD_NED_GAUSS)
    north, _, down = EARTH_FIELD_NED_GAUSS
    assert s_east.mag_gauss == pytest.approx((0.0, -north, down), abs=1e-12)  # north is on the left


def test_white_noise_std_roughly_matches_the_vehicle_noise():
    state = spinning_hover()
    truth_accel = plant.specific_force_body_m_s2(QUIET, state)
    out = samples(WHITE_ONLY, 5, 20000, state)
    n = WHITE_ONLY.noise
    for axis in range(3):
        gyro_err = [s.gyro_rad_s[axis] - state.rate_rad_s[axis] for s in out]
        accel_err = [s.accel_m_s2[axis] - truth_accel[axis] for s in out]
        assert statistics.pstdev(gyro_err) == pytest.approx(n.gyro_noise_rad_s, rel=0.05)
        assert statistics.pstdev(accel_err) == pytest.approx(n.accel_noise_m_s2, rel=0.05)
        assert abs(statistics.fmean(gyro_err)) < 5 * n.gyro_noise_rad_s / math.sqrt(len(out))
    assert statistics.pstdev([s.baro_alt_m - 12.0 for s in out]) == pytest.approx(n.baro_noise_m, rel=0.05)


def test_bias_random_walk_grows_with_sqrt_of_time():
    steps, runs = 100, 400
    finals = []
    for seed in range(runs):
        model = SensorModel(NOISY.noise, seed)
        for _ in range(steps):
            model.sample(NOISY, plant.ground_state(NOISY), DT_S)
        finals.append(model.gyro_bias_rad_s[0])
    expected = NOISY.noise.gyro_bias_walk_rad_s2 * math.sqrt(steps * DT_S)
    assert statistics.pstdev(finals) == pytest.approx(expected, rel=0.15)


def test_pressure_and_baro_altitude_agree_through_isa():
    for s in samples(NOISY, 9, 50):
        assert isa_altitude_m(s.pressure_hpa) == pytest.approx(s.baro_alt_m, abs=1e-6)


def test_negative_or_non_finite_dt_is_rejected():
    model = SensorModel(NOISY.noise, 0)
    for dt in (-0.001, math.nan, math.inf):
        with pytest.raises(ValueError):
            model.sample(NOISY, plant.ground_state(NOISY), dt)


def test_the_daemon_reads_a_pressure_only_sample_as_the_plants_altitude():
    """Third-party simulators may flag only abs_pressure: the daemon inverts the plant's own ISA formula."""
    model = SensorModel(NOISY.noise, 3, home_alt_amsl_m=3000.0)  # a mountain field: formulas part by ~0.4 m
    for s in (model.sample(NOISY, spinning_hover(), DT_S) for _ in range(20)):
        frame = codec.encode_hil_sensor(0, 1, 1, 0, s.accel_m_s2, s.gyro_rad_s, s.mag_gauss, s.pressure_hpa, 0.0,
                                        0.0, s.temperature_c, ABS_PRESSURE_BIT, 0)
        hs = codec.decode_hil_sensor(frame)
        assert hs is not None
        # float32 on the wire: 1e-7 of ~700 hPa is ~1 cm of altitude
        assert baro_altitude_m(hs) == pytest.approx(s.baro_alt_m, abs=0.05)


def test_noise_draws_run_on_across_batches_as_one_seeded_stream():
    """Normals hands out one stream in batches: the draws straddling a batch's end are the stream's next
    ones (not a restart), a seed repeats it, and another seed or another stream of it does not."""
    n = Normals.BATCH
    a, b = Normals(7), Normals(7)
    xs = [a.take(1)[0] for _ in range(n - 1)] + a.take(3) + a.take(1)
    ref = np.random.Generator(np.random.PCG64(7)).standard_normal(2 * n)
    assert xs[:n - 1] == ref[:n - 1].tolist()
    assert xs[n - 1:n + 2] == ref[n:n + 3].tolist()  # the batch's last draw skipped: three come from the next
    assert xs[-1] == ref[n + 3]
    assert b.take(5) == ref[:5].tolist()
    assert Normals(8).take(1)[0] != ref[0]
    assert Normals(7, stream=1).take(5) != ref[:5].tolist()
    assert all(type(x) is float for x in a.take(3))
