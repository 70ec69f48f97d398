"""Every quantity the committed campaign randomises (sitl/eval/campaign/config.py ``randomise``): drawn from the run's
seed, within its range, across the range, into the plant only (the controller keeps the nominal vehicle and its
25 ms rotor lag)."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from autopilot.core.frames import q_to_euler
from sitl.eval.campaign.config import CampaignScenario, load_campaign, randomise, run_seed
from sitl.eval.scenario import Scenario

from core_helpers import SCENARIOS

RUNS = 200
NOMINAL_LAG_S = 0.025
SPAN = 0.8  # the draws of RUNS runs cover at least this share of each range


@pytest.fixture(scope="module")
def cs() -> CampaignScenario:
    return load_campaign(SCENARIOS / "campaign_double_flip.yaml")


@pytest.fixture(scope="module")
def draws(cs) -> list[tuple[Scenario, dict[str, float]]]:
    return [randomise(cs, run_seed(1, i)) for i in range(RUNS)]


def _tilt_deg(axis: int) -> Callable[[CampaignScenario, Scenario], float]:
    return lambda cs, s: math.degrees(q_to_euler(s.spec.start.q())[axis])


def _ratio(get: Callable[[Scenario], float]) -> Callable[[CampaignScenario, Scenario], float]:
    return lambda cs, s: get(s) / get(cs.scenario)


def _noise(level: str) -> Callable[[CampaignScenario, Scenario], float]:
    return lambda cs, s: getattr(s.vehicle.noise, level) / getattr(cs.noise, level)


# name: (the range from the campaign section, the drawn value read back from the randomised scenario)
QUANTITIES: dict[str, tuple[Callable[[CampaignScenario], tuple[float, float]],
                            Callable[[CampaignScenario, Scenario], float]]] = {
    "mass": (lambda cs: cs.ranges.mass_scale, _ratio(lambda s: s.vehicle.mass_kg)),
    "inertia_x": (lambda cs: cs.ranges.inertia_scale, _ratio(lambda s: s.vehicle.inertia_kg_m2[0])),
    "inertia_y": (lambda cs: cs.ranges.inertia_scale, _ratio(lambda s: s.vehicle.inertia_kg_m2[1])),
    "inertia_z": (lambda cs: cs.ranges.inertia_scale, _ratio(lambda s: s.vehicle.inertia_kg_m2[2])),
    "rotor_lag": (lambda cs: cs.ranges.motor_time_constant_s, lambda cs, s: s.vehicle.motor_time_constant_s),
    "vibration_accel": (lambda cs: cs.ranges.vibration_scale, _ratio(lambda s: s.vehicle.imu.vibration_accel_m_s2)),
    "vibration_gyro": (lambda cs: cs.ranges.vibration_scale, _ratio(lambda s: s.vehicle.imu.vibration_gyro_rad_s)),
    "imbalance": (lambda cs: cs.ranges.imbalance_spread, lambda cs, s: s.vehicle.imu.imbalance_spread),
    "gyro_noise": (lambda cs: cs.ranges.noise_scale, _noise("gyro_noise_rad_s")),
    "accel_noise": (lambda cs: cs.ranges.noise_scale, _noise("accel_noise_m_s2")),
    "battery": (lambda cs: cs.ranges.battery_charge, lambda cs, s: s.vehicle.battery.charge_start),
    "roll0": (lambda cs: (-cs.ranges.tilt_deg, cs.ranges.tilt_deg), _tilt_deg(0)),
    "pitch0": (lambda cs: (-cs.ranges.tilt_deg, cs.ranges.tilt_deg), _tilt_deg(1)),
}


def test_the_committed_ranges_are_the_issues(cs):
    r = cs.ranges
    assert r.motor_time_constant_s == (0.015, 0.050) and r.mass_scale == (0.9, 1.1) and r.inertia_scale == (0.8, 1.2)
    assert r.tilt_deg == 0.5
    assert r.vibration_scale[1] > r.vibration_scale[0] > 0.0 and r.imbalance_spread[1] > r.imbalance_spread[0]
    assert r.noise_scale[1] > r.noise_scale[0] > 0.0 and r.battery_charge[1] > r.battery_charge[0]
    assert cs.scenario.vehicle.imu.vibration_accel_m_s2 > 0.0 and cs.noise.gyro_noise_rad_s > 0.0  # something to scale


@pytest.mark.parametrize("name", sorted(QUANTITIES))
def test_each_randomised_quantity_is_drawn_within_its_range_and_across_it(cs, draws, name):
    get_range, read = QUANTITIES[name]
    lo, hi = get_range(cs)
    values = [read(cs, s) for s, _ in draws]
    assert all(lo - 1e-9 <= v <= hi + 1e-9 for v in values), (name, min(values), max(values), lo, hi)
    assert max(values) - min(values) >= SPAN * (hi - lo), (name, min(values), max(values))


@pytest.mark.parametrize("name", sorted(QUANTITIES))
def test_each_randomised_quantity_is_the_same_for_a_seed_and_differs_across_seeds(cs, name):
    _, read = QUANTITIES[name]
    seeds = [run_seed(7, i) for i in range(5)]
    first = [read(cs, randomise(cs, s)[0]) for s in seeds]
    assert first == [read(cs, randomise(cs, s)[0]) for s in seeds]
    assert len(set(first)) == len(first)


def test_vibration_scales_accel_and_gyro_together_and_noise_every_level_together(cs, draws):
    nominal = cs.scenario.vehicle
    for s, p in draws[:20]:
        assert s.vehicle.imu.vibration_gyro_rad_s / nominal.imu.vibration_gyro_rad_s == pytest.approx(
            p["vibration_scale"])
        assert s.vehicle.imu.vibration_accel_m_s2 / nominal.imu.vibration_accel_m_s2 == pytest.approx(
            p["vibration_scale"])
        levels = zip(vars(s.vehicle.noise).values(), vars(cs.noise).values())
        assert all(a == pytest.approx(p["noise_scale"] * b) for a, b in levels)


def test_esc_telemetry_is_on_in_some_runs_and_off_in_others_about_as_often_as_asked(cs, draws):
    on = [s.vehicle.esc_telemetry.enabled for s, _ in draws]
    assert [p["esc_telemetry"] for _, p in draws] == [float(x) for x in on]
    expected = cs.ranges.esc_telemetry_probability * RUNS
    assert abs(sum(on) - expected) < 4.0 * math.sqrt(expected * (1.0 - cs.ranges.esc_telemetry_probability))


def test_the_controller_keeps_the_nominal_vehicle_and_its_25_ms_lag_whatever_the_plant_draws(cs, draws):
    assert cs.scenario.model.motor_time_constant_s == NOMINAL_LAG_S
    lags = [s.vehicle.motor_time_constant_s for s, _ in draws]
    assert min(lags) < NOMINAL_LAG_S < max(lags)
    assert all(s.model is cs.scenario.model for s, _ in draws)
