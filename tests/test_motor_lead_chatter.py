"""Issue 14 item 5: a motor lead that never chatters. In a steady hover the motor commands' standard deviation
stays below 0.02 of full scale for any rotor lag from 5 to 80 ms, on the shipped vehicle files that have a noisy
IMU (config/vehicle.yaml and the 5" racer config/vehicle_racer5.yaml, with and without ESC telemetry,
config/vehicle_noisy.yaml and PX4's SIH quad config/vehicle_px4_sih.yaml, whose rotors have no inertia;
config/vehicle_ideal.yaml's IMU is noiseless), flown offline by the shipped defaults
(config/controller.yaml) told the vehicle's lag.

Unbounded, the lead's gain alpha_e / alpha grows with the lag (3.4 at 50 ms, 5.4 at 80 ms for the 14 ms target),
and on the realistic vehicle without telemetry a 50 ms rotor's hover ran into a limit cycle (std 0.27).
``MOT_LEAD_GMAX`` 3 bounds it (autopilot/core/motor_model.py).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autopilot.params.vehicle_file import load_vehicle
from sitl.eval.offline import run_offline
from sitl.eval.record import COLUMNS
from sitl.eval.scenario import Scenario, load_scenario
from sitl.eval.sweep import plant_at
from sitl.paths import CONFIG, SCENARIOS

MOTORS = [COLUMNS.index(f"m{i}") for i in range(1, 5)]
T = COLUMNS.index("t_s")
STD_MAX = 0.02
SETTLE_S = 1.0


def hover(vehicle_file: str, lag_s: float, telemetry: bool) -> Scenario:
    """3 s of hover at 10 m on ``vehicle_file`` with rotor lag ``lag_s``, the controller told it."""
    scn = load_scenario(SCENARIOS / "paper_double_flip_realistic.yaml")
    sf = scn.spec
    scn = dataclasses.replace(scn, spec=dataclasses.replace(
        sf, duration_s=3.0, maneuver=dataclasses.replace(sf.maneuver, kind="hover")))
    vehicle = load_vehicle(CONFIG / vehicle_file)
    vehicle = dataclasses.replace(vehicle, motor_time_constant_s=lag_s,
                                  esc_telemetry=dataclasses.replace(vehicle.esc_telemetry, enabled=telemetry))
    scn = dataclasses.replace(scn, vehicle=vehicle, model=vehicle)
    return plant_at(scn, "motor_time_constant_s", lag_s)


FLOWN = [("vehicle.yaml", False), ("vehicle.yaml", True), ("vehicle_noisy.yaml", False),
         ("vehicle_racer5.yaml", False), ("vehicle_racer5.yaml", True), ("vehicle_px4_sih.yaml", False)]


def test_every_shipped_vehicle_file_with_a_noisy_imu_is_flown_here():
    for path in sorted(CONFIG.glob("vehicle*.yaml")):
        v = load_vehicle(path)
        if v.noise.gyro_noise_rad_s > 0.0 or v.imu.vibration_gyro_rad_s > 0.0:
            assert (path.name, False) in FLOWN, path.name
            assert not v.esc_telemetry.enabled or (path.name, True) in FLOWN, path.name


@pytest.mark.parametrize("vehicle_file, telemetry", FLOWN)
@pytest.mark.parametrize("lag_s", [0.005, 0.025, 0.05, 0.08])
def test_the_hover_s_motor_commands_do_not_chatter(vehicle_file: str, telemetry: bool, lag_s: float) -> None:
    rec = run_offline(hover(vehicle_file, lag_s, telemetry), "adrc", seed=1).record
    steady = rec[rec[:, T] > SETTLE_S][:, MOTORS]
    assert len(steady) > 500
    std = np.std(steady, axis=0)
    assert float(std.max()) < STD_MAX, std
