"""Issue 13's acceptance on the realistic vehicle (config/vehicle.yaml), offline at 500 Hz, seeds 1-3 (1-9: noise).

ADRC with the shipped defaults (config/controller.yaml) on the paper's double flip, the controller told the
nominal 25 ms rotor lag; ESC telemetry on or off per test. The flights are chaotic in their last bits, so
every limit is judged on each of three seeds and the ratios against the PID on their medians. The figures
each limit was set against are in docs/results.md ("The flight core on the realistic vehicle").
"""

from __future__ import annotations

import dataclasses
import statistics

import numpy as np
import pytest

from autopilot.core.flip import ALTITUDE_AFTER_ROTATION_S
from autopilot.core.frames import tilt_rad
from sitl.eval.metrics import Metrics
from sitl.eval.offline import run_offline
from sitl.eval.record import COLUMNS
from sitl.eval.scenario import Scenario, load_scenario
from sitl.eval.sweep import plant_at
from sitl.paths import SCENARIOS

SEEDS = (1, 2, 3)
# Under 0.05 rad/s of gyro noise the RMS moves from seed to seed by as much as the ADRC-PID gap (with telemetry
# 0.198-0.235 against 0.197-0.213 over seeds 1-15; medians of three seeds gave ratios 1.00-1.11): nine seeds.
NOISE_SEEDS = tuple(range(1, 10))
PAPER = SCENARIOS / "paper_double_flip_realistic.yaml"


def scenario(path=PAPER, telemetry: bool = True, **plant: float) -> Scenario:  # type: ignore[no-untyped-def]
    scn = plant_at(load_scenario(path), "esc_telemetry.enabled", 1.0 if telemetry else 0.0)
    for field, value in plant.items():
        scn = plant_at(scn, field.replace("__", "."), value)
    return scn


def flights(scn: Scenario, controller: str = "adrc", seeds: tuple[int, ...] = SEEDS) -> list[Metrics]:
    return [run_offline(scn, controller, seed=s, record=False).metrics for s in seeds]


def rms(ms: list[Metrics]) -> float:
    return statistics.median(m.rms_rate_error_rad_s for m in ms)


@pytest.mark.parametrize("telemetry", [False, True])
def test_paper_flip_meets_the_tight_criteria(telemetry: bool) -> None:
    for m in flights(scenario(telemetry=telemetry)):
        assert m.peak_rate_error_rad_s < 2.5
        assert m.rms_rate_error_rad_s < (0.35 if telemetry else 0.5)
        assert m.attitude_error_deg_end < 1.5
        assert m.attitude_error_deg_settled < 1.0
        assert m.altitude_lost_m < 1.0


@pytest.mark.parametrize("lag_s", [0.015, 0.05])
def test_a_plant_lag_the_controller_does_not_know_with_esc_telemetry(lag_s: float) -> None:
    """The rpm reports' lag fit (autopilot/core/lag_estimator.py RotorLagFit) finds the plant's."""
    for m in flights(scenario(telemetry=True, motor_time_constant_s=lag_s)):
        assert m.rms_rate_error_rad_s < 0.4


@pytest.mark.parametrize("lag_s", [0.015, 0.035, 0.05])
def test_a_plant_lag_the_controller_does_not_know_without_telemetry(lag_s: float) -> None:
    """The in-flight estimate reads the lag off the climb before the rotation (autopilot/core/thrust_lag.py):
    told 25 ms, a 50 ms rotor flew RMS 0.89 rad/s before it, 0.24 told the truth."""
    for m in flights(scenario(telemetry=False, motor_time_constant_s=lag_s)):
        assert m.rms_rate_error_rad_s < 0.6


def test_the_observer_told_of_no_lag_and_no_telemetry_flies_no_worse_than_the_pid() -> None:
    """The in-flight multiple-model estimate (LagEstimator) against the PID, which needs no lag model."""
    scn = scenario(telemetry=False)
    scn = dataclasses.replace(scn, spec=dataclasses.replace(scn.spec, eso_motor_model=False))
    adrc, pid = flights(scn), flights(scn, "pid")
    assert max(m.rms_rate_error_rad_s for m in adrc) < 2.0  # it tumbled before (RMS 18 rad/s)
    assert rms(adrc) <= 1.0 * rms(pid)


@pytest.mark.parametrize("telemetry", [False, True])
def test_extra_gyro_noise_costs_adrc_no_more_than_the_pid(telemetry: bool) -> None:
    """Medians of nine seeds (issue 13: ADRC <= 1.0 x the PID). With telemetry, session 25 (the slow parts at their
    own rates): the nine-seed blocks of seeds 1-54 gave 0.951-0.981 (all 27 of 1-27: 0.974, of 28-54: 0.967);
    session 24, every part at every step: 0.946-0.980 (0.963, 0.968); session 23's 12 ms lead and 16 ms preview
    1.03-1.06. Without telemetry 0.74 on seeds 1-3 (0.70 on 1-9, session 24)."""
    scn = scenario(telemetry=telemetry, noise__gyro_noise_rad_s=0.05)
    adrc = flights(scn, seeds=NOISE_SEEDS)
    assert rms(adrc) <= 1.0 * rms(flights(scn, "pid", NOISE_SEEDS))
    assert max(m.altitude_lost_m for m in adrc) < 1.0


@pytest.mark.parametrize("telemetry, ratio", [(False, 0.7), (True, 0.5)])
def test_eq12s_1_5_n_m_disturbance_costs_adrc_at_most_the_issues_share_of_the_pids_error(
        telemetry: bool, ratio: float) -> None:
    """eq 12 read in N m: an 8 Hz tone the observer models once the tracker locks it (autopilot/core/tone.py).
    Medians 0.35 against the PID's 0.90 with telemetry, 0.42 against 0.95 without (0.39 and 0.44; session 25)."""
    scn = scenario(SCENARIOS / "flip_disturbance_nm_realistic.yaml", telemetry=telemetry)
    adrc = flights(scn)
    assert rms(adrc) <= ratio * rms(flights(scn, "pid"))
    assert max(m.peak_rate_error_rad_s for m in adrc) < 2.5


@pytest.mark.parametrize("telemetry, ratio", [(False, 0.7), (True, 0.5)])
def test_the_inertia_model_30_percent_low(telemetry: bool, ratio: float) -> None:
    """With ESC telemetry the flip's first ramp teaches ADRC the inertia (autopilot/core/inertia_estimate.py):
    medians 0.29 against the PID's 0.61 (0.48, session 25; 0.33 before it); without, 0.31 against 0.49 (0.63), J as
    configured."""
    scn = scenario(SCENARIOS / "flip_inertia_minus30_realistic.yaml", telemetry=telemetry)
    assert rms(flights(scn)) <= ratio * rms(flights(scn, "pid"))


def test_rotor_vibration_of_30_m_s2_on_the_accelerometer_leaves_the_vehicle_level_after_the_flip() -> None:
    """19 m/s^2 per rotor: at hover the accelerometer swings +-28 to +-56 m/s^2 on its worst axis (seeds 1-3).
    The tilt correction reads a 10 Hz low-pass of it (autopilot/core/estimator.py), so 2 s after the
    rotation the vehicle is level within 1 deg."""
    scn = scenario(telemetry=True, imu__vibration_accel_m_s2=19.0)
    scn = dataclasses.replace(scn, spec=dataclasses.replace(scn.spec, duration_s=4.0))
    flip = scn.spec.maneuver.flip_spec()
    t_check = scn.spec.maneuver.start_s + flip.times_s()[4] + 2.0
    assert t_check > scn.spec.maneuver.start_s + flip.times_s()[4] + ALTITUDE_AFTER_ROTATION_S
    col = {c: i for i, c in enumerate(COLUMNS)}
    for seed in SEEDS:
        rec = run_offline(scn, "adrc", seed=seed).record
        row = rec[int(np.searchsorted(rec[:, col["t_s"]], t_check))]
        q = (row[col["qw"]], row[col["qx"]], row[col["qy"]], row[col["qz"]])
        assert np.degrees(tilt_rad(q)) < 1.0
