"""Rotor-synchronous vibration on the simulated IMU (sitl/plant/vibration.py through sitl/plant/sensors.py).

Every figure is worked by hand in the test's docstring. The default vehicle
hovers at Omega_h = sqrt(m g / (4 k_f)) = sqrt(1.033 * 9.81 / (4 * 8e-6))
= sqrt(316,679.1) = 562.742 rad/s (89.56 Hz). Rotor 1 is front right at
(0.1591, 0.1591) m and turns CCW (s = +1), so in body x-y it turns from x
towards -y (sigma = -1); rotor 3 (front left) turns the other way.
"""

from __future__ import annotations

import cmath
import dataclasses
import math

import pytest

from autopilot.core.vehicle import SensorNoise
from autopilot.params.vehicle_file import default_vehicle
from sitl.plant import dynamics as plant
from sitl.plant.sensors import SensorModel

DT_S = 0.002  # 500 Hz
OMEGA_H = 562.7424477503008  # rad/s, as above
QUIET = default_vehicle()
OFF = QUIET.imu
A_HOVER = 2.0  # m/s^2: the accelerometer's rotor tone at hover speed
G_HOVER = 0.1  # rad/s: the gyro's


def vehicle_with(**imu: float) -> object:
    return dataclasses.replace(QUIET, imu=dataclasses.replace(OFF, **imu))


def run(vehicle, speeds_of_k, n: int, seed: int = 1, noise: SensorNoise | None = None):
    """n samples of a level hover at 10 m with rotor speeds speeds_of_k(k); minus the truth."""
    model = SensorModel(noise or vehicle.noise, seed)
    out = []
    for k in range(n):
        state = dataclasses.replace(plant.hover_state(vehicle, 10.0), rotor_speed_rad_s=speeds_of_k(k))
        s = model.sample(vehicle, state, DT_S)
        truth = plant.specific_force_body_m_s2(vehicle, state)
        out.append((tuple(g - t for g, t in zip(s.gyro_rad_s, state.rate_rad_s)),
                    tuple(a - t for a, t in zip(s.accel_m_s2, truth))))
    return out


def angle_steps(xy: list[complex]) -> list[float]:
    return [cmath.phase(b / a) for a, b in zip(xy, xy[1:])]


def test_the_rotor_tone_turns_in_the_rotor_plane_at_the_rotor_speed_with_amplitude_in_omega_squared():
    """Rotor 1 alone at hover speed: |a_xy| = A = 2.0 m/s^2 at every sample, turning by
    -Omega dt = -562.742 * 0.002 = -1.12548 rad per sample (sigma = -1). At twice the speed the
    amplitude is 2^2 A = 8.0 m/s^2 and the turn -2.25097 rad per sample. Nothing on z (no blade pass)."""
    v = vehicle_with(vibration_accel_m_s2=A_HOVER)
    for factor, amplitude in ((1.0, 2.0), (2.0, 8.0)):
        out = run(v, lambda k, f=factor: (f * OMEGA_H, 0.0, 0.0, 0.0), 50)
        xy = [complex(a[0], a[1]) for _, a in out]
        assert [abs(c) for c in xy] == pytest.approx([amplitude] * 50, rel=1e-12)
        assert angle_steps(xy) == pytest.approx([-1.1254848955006016 * factor] * 49, rel=1e-9)
        assert all(a[2] == pytest.approx(0.0, abs=1e-12) for _, a in out)


def test_the_blade_pass_tone_is_axial_at_blades_times_the_rotor_frequency():
    """Rotor 1 alone at Omega = 2 pi 100 rad/s (100 Hz; r^2 = Omega^2 / Omega_h^2 = 394,784.18 /
    316,679.06 = 1.246638), two blades, blade-pass ratio 0.5: a_z = 0.5 A r^2 cos(2 phi), amplitude
    0.5 * 2.0 * 1.246638 = 1.246638 m/s^2 at 200 Hz. Over
    one second (500 samples, 200 whole periods) the DFT at 200 Hz holds all of it, and 200 Hz is
    below the 250 Hz Nyquist frequency so it is not folded."""
    omega = 2.0 * math.pi * 100.0
    v = vehicle_with(vibration_accel_m_s2=A_HOVER, blades=2, blade_pass_ratio=0.5)
    az = [a[2] for _, a in run(v, lambda k: (omega, 0.0, 0.0, 0.0), 500)]
    bin_200 = sum(x * cmath.exp(-2j * math.pi * 200.0 * k * DT_S) for k, x in enumerate(az)) * 2.0 / 500
    bin_100 = sum(x * cmath.exp(-2j * math.pi * 100.0 * k * DT_S) for k, x in enumerate(az)) * 2.0 / 500
    assert abs(bin_200) == pytest.approx(0.5 * A_HOVER * (omega / OMEGA_H) ** 2, rel=1e-9)
    assert abs(bin_200) == pytest.approx(1.246638, rel=1e-6)
    assert abs(bin_100) == pytest.approx(0.0, abs=1e-9)


def test_the_gyro_rocks_across_the_rotor_force_and_across_the_arm_at_blade_pass():
    """Rotor 1 alone at hover, gyro only: the rotor tone is G (sigma sin phi, -cos phi), magnitude
    G = 0.1 rad/s and at right angles to the accelerometer's (cos phi, sigma sin phi). With a
    blade-pass ratio 1 the blade-pass part rocks about the axis across arm 1, (y, -x)/|r| =
    (1, -1)/sqrt2: the gyro minus its rotor tone lies on that line, at most 0.1 rad/s."""
    v = vehicle_with(vibration_accel_m_s2=A_HOVER, vibration_gyro_rad_s=G_HOVER)
    for g, a in run(v, lambda k: (OMEGA_H, 0.0, 0.0, 0.0), 20):
        assert math.hypot(g[0], g[1]) == pytest.approx(G_HOVER, rel=1e-12) and g[2] == 0.0
        assert g[0] * a[0] + g[1] * a[1] == pytest.approx(0.0, abs=1e-12)
    v = vehicle_with(vibration_gyro_rad_s=G_HOVER, blade_pass_ratio=1.0)
    v_tone = vehicle_with(vibration_gyro_rad_s=G_HOVER)
    both, tone = run(v, lambda k: (OMEGA_H, 0.0, 0.0, 0.0), 20), run(v_tone, lambda k: (OMEGA_H, 0.0, 0.0, 0.0), 20)
    for (g, _), (g_tone, _) in zip(both, tone):
        dx, dy = g[0] - g_tone[0], g[1] - g_tone[1]
        assert dx == pytest.approx(-dy, abs=1e-15) and math.hypot(dx, dy) <= G_HOVER * (1 + 1e-12)


def test_each_rotor_has_its_own_imbalance_from_the_seed_within_the_spread():
    """Spread 0.3: each rotor alone at hover reads |a_xy| = A b_i with b_i in [0.7, 1.3]; the four
    differ, the same seed gives the same four and another seed others."""

    def factors(seed: int) -> list[float]:
        v = vehicle_with(vibration_accel_m_s2=1.0, imbalance_spread=0.3)
        out = []
        for i in range(4):
            speeds = tuple(OMEGA_H if j == i else 0.0 for j in range(4))
            (_, a), = run(v, lambda k, s=speeds: s, 1, seed=seed)
            out.append(math.hypot(a[0], a[1]))
        return out

    b = factors(5)
    assert all(0.7 <= x <= 1.3 for x in b) and len(set(b)) == 4
    assert factors(5) == b and factors(6) != b


def test_the_phase_integrates_a_changing_rotor_speed():
    """Rotor 1 ramps linearly from Omega_h to 2 Omega_h over 100 samples: its phase advances by the
    integral, Omega_h T + (Omega_h / T) T^2 / 2 = 1.5 Omega_h T with T = 0.2 s, i.e. 1.5 * 562.742
    * 0.2 = 168.823 rad, so the accelerometer vector has turned by -168.823 rad (unwrapped), and
    its amplitude has grown to 4 A."""
    v = vehicle_with(vibration_accel_m_s2=A_HOVER)
    out = run(v, lambda k: (OMEGA_H * (1.0 + k / 100.0), 0.0, 0.0, 0.0), 101)
    xy = [complex(a[0], a[1]) for _, a in out]
    assert sum(angle_steps(xy)) == pytest.approx(-1.5 * OMEGA_H * 0.2, rel=1e-9)
    assert abs(xy[-1]) == pytest.approx(4.0 * A_HOVER, rel=1e-12)


def test_vibration_draws_nothing_from_the_noise_stream():
    """With white noise and bias walk on, the readings with vibration minus those without are exactly
    the vibration alone (no noise): the noise's random stream is the same draw for draw."""
    noise = SensorNoise(gyro_noise_rad_s=0.01, gyro_bias_walk_rad_s2=0.001, accel_noise_m_s2=0.1,
                        accel_bias_walk_m_s3=0.01, baro_noise_m=0.1)
    noisy = dataclasses.replace(QUIET, noise=noise)
    shaking = dataclasses.replace(noisy, imu=dataclasses.replace(OFF, vibration_accel_m_s2=A_HOVER,
                                                                  vibration_gyro_rad_s=G_HOVER,
                                                                  imbalance_spread=0.2, blade_pass_ratio=0.5))
    speeds = lambda k: (OMEGA_H, 0.9 * OMEGA_H, 1.1 * OMEGA_H, OMEGA_H)  # noqa: E731
    with_vib, without = run(shaking, speeds, 200, noise=noise), run(noisy, speeds, 200, noise=noise)
    vib_only = run(dataclasses.replace(shaking, noise=QUIET.noise), speeds, 200, noise=QUIET.noise)
    for (g1, a1), (g0, a0), (gv, av) in zip(with_vib, without, vib_only):
        assert [x - y for x, y in zip(g1 + a1, g0 + a0)] == pytest.approx(list(gv + av), abs=1e-12)


def test_a_stopped_rotor_does_not_vibrate():
    v = vehicle_with(vibration_accel_m_s2=A_HOVER, vibration_gyro_rad_s=G_HOVER, blade_pass_ratio=1.0)
    assert all(g == (0.0, 0.0, 0.0) and a == (0.0, 0.0, 0.0) for g, a in run(v, lambda k: (0.0,) * 4, 10))


def test_the_all_off_imu_is_no_chip_and_reads_as_before():
    """An internal rate alone changes nothing, so there is no chip and the readings equal those of the
    default (idealised) vehicle, noise included, bit for bit."""
    noise = SensorNoise(0.01, 0.001, 0.1, 0.01, 0.1)
    base = dataclasses.replace(QUIET, noise=noise)
    v = dataclasses.replace(base, imu=dataclasses.replace(OFF, imbalance_spread=0.3, blades=3,
                                                            blade_pass_ratio=0.5, internal_rate_hz=8000.0))
    model = SensorModel(noise, 9)
    state = plant.hover_state(v, 10.0)
    assert model.sample(v, state, DT_S) is not None and model.chip is None
    speeds = lambda k: (OMEGA_H,) * 4  # noqa: E731
    assert run(v, speeds, 50, seed=9) == run(base, speeds, 50, seed=9)
