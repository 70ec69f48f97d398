"""The pack the motors run on (sitl/plant/battery.py): its voltage sags with current and charge and sets
the rotors' top speed; its charge falls by the current's integral. Hand-worked values throughout.

The motor is tests/test_motor_model_plant.py's 2212-class one (Kt = 0.0103797 N m/A, I0 0.5 A, k_drag =
k_m k_f = 1.28e-7 N m s^2); rotor_speed_max_rad_s 1000 is rated at 3.7 V per cell, 14.8 V on 4S.
"""

from __future__ import annotations

import dataclasses

import pytest

from autopilot.core.vehicle import BatterySpec, MotorSpec
from autopilot.params.vehicle_file import default_vehicle
from sitl.eval.scenario import DisturbanceSpec
from sitl.plant import dynamics as plant
from sitl.plant.battery import ocv_per_cell_v
from sitl.plant.rotors import hover_command
from sitl.plant.sim_plant import SimPlant
from sitl.plant.state import PlantState

IDEAL = default_vehicle()
MOTOR = MotorSpec(kv_rpm_v=920.0, current_max_a=20.0, no_load_current_a=0.5, esc_brake=False)
NO_TORQUE = (0.0, 0.0, 0.0)
DT_S = 0.002
FULL = (1.0, 1.0, 1.0, 1.0)


def with_pack(cells: int = 4, capacity_ah: float = 2.0, r_ohm: float = 0.05, charge: float = 0.5):
    return dataclasses.replace(IDEAL, motor=MOTOR, battery=BatterySpec(cells, capacity_ah, r_ohm, charge))


def spinning(vehicle, speed: float, charge: float) -> PlantState:
    return dataclasses.replace(plant.hover_state(vehicle, 50.0), rotor_speed_rad_s=(speed,) * 4, charge=charge)


def run(vehicle, state: PlantState, cmd, seconds: float) -> PlantState:
    for _ in range(round(seconds / DT_S)):
        state = plant.step(vehicle, state, cmd, NO_TORQUE, DT_S)
    return state


@pytest.mark.parametrize("charge, volts", [(1.0, 4.20), (0.5, 3.84), (0.0, 3.27),
                                           (0.55, 3.855),  # halfway between 3.84 (50 %) and 3.87 (60 %)
                                           (0.05, 3.48),  # the knee: halfway between 3.27 and 3.69
                                           (1.2, 4.20), (-0.1, 3.27)])
def test_a_resting_cell_reads_the_lipo_chart(charge, volts):
    assert ocv_per_cell_v(charge) == pytest.approx(volts, abs=1e-12)


def test_the_pack_sags_by_current_times_resistance_and_the_top_speed_with_it():
    """4S at half charge (E = 4 x 3.84 = 15.36 V), 0.05 ohm, command 1. Rotors at Omega hold when
    Omega = a (E - I R), a = 1000 / 14.8 = 67.5676 rad/s/V, each motor giving the drag torque on
    k_drag Omega^2 / Kt + I0 at duty 1: I = 4 (k_drag Omega^2 / Kt + I0), so beta Omega^2 + Omega - gamma = 0
    with beta = 4 a R k_drag / Kt = 1.66646e-4, gamma = a E - 4 a R I0 = 1037.838 - 6.757 = 1031.081:
    Omega = (sqrt(1 + 4 beta gamma) - 1) / (2 beta) = 896.997 rad/s on I = 41.689 A, V = 15.36 - 41.689 x
    0.05 = 13.2756 V (1000 x 13.2756 / 14.8 = 896.997). 2 Ah lose 41.689 x 0.002 / 7200 = 1.15802e-5."""
    v = with_pack()
    end = plant.step(v, spinning(v, 896.997, 0.5), FULL, NO_TORQUE, DT_S)
    assert end.rotor_speed_rad_s[0] == pytest.approx(896.997, abs=1e-3)
    assert end.pack_current_a == pytest.approx(41.689, abs=1e-3)
    assert 0.5 - end.charge == pytest.approx(1.15802e-5, rel=1e-4)


def test_a_full_pack_at_rest_lifts_the_top_speed_above_the_rated_one():
    """No resistance, full charge: 4 x 4.20 = 16.8 V against the rated 14.8 V, 1000 x 16.8 / 14.8 = 1135.135."""
    v = with_pack(charge=1.0, r_ohm=0.0)
    end = plant.step(v, spinning(v, 1135.135, 1.0), FULL, NO_TORQUE, 1e-6, substeps=1)
    assert (end.rotor_speed_rad_s[0] - 1135.135) / 1e-6 == pytest.approx(0.0, abs=1.0)  # held, not spun up


@pytest.mark.parametrize("r_ohm, settled, current", [
    (0.0, 1037.838, None),  # a E: no sag
    (0.05, 896.997, 41.689),  # the fixed point above
    # beta = 1.66646e-3, gamma = 1037.838 - 67.568 = 970.270: Omega = 519.875 on 15.332 A (V = 7.694 V)
    (0.5, 519.875, 15.332),
])
def test_under_load_the_rotors_settle_at_the_top_speed_the_sagging_pack_leaves(r_ohm, settled, current):
    """From 600 rad/s at command 1, 1 s on a 100 Ah pack (its charge barely moves): the rotors settle where
    the quadratic of the test above puts them, and stay there even on a stiff loop (0.5 ohm: solving the
    sag with the last step's current instead would alternate between two speeds from step to step)."""
    v = with_pack(capacity_ah=100.0, r_ohm=r_ohm)
    state = run(v, spinning(v, 600.0, 0.5), FULL, 1.0)
    after = plant.step(v, state, FULL, NO_TORQUE, DT_S)
    assert state.rotor_speed_rad_s[0] == pytest.approx(settled, abs=0.02)
    assert after.rotor_speed_rad_s[0] == pytest.approx(state.rotor_speed_rad_s[0], abs=1e-3)
    if current is not None:
        assert state.pack_current_a == pytest.approx(current, abs=0.01)


def test_the_charge_falls_by_the_integral_of_the_pack_current_over_the_capacity():
    v = with_pack(capacity_ah=1.0, charge=0.8)
    state = spinning(v, 700.0, 0.8)
    drawn_as = 0.0
    for _ in range(500):
        state = plant.step(v, state, (0.7, 0.75, 0.7, 0.65), NO_TORQUE, DT_S)
        drawn_as += state.pack_current_a * DT_S
    assert 0.8 - state.charge == pytest.approx(drawn_as / 3600.0, rel=1e-9)
    assert drawn_as / 3600.0 > 1e-3  # about 10 A for 1 s out of 1 Ah


def test_the_hover_state_and_command_hover_on_a_realistic_pack():
    """4S 3 Ah at 90 % (OCV 4 x 4.11 = 16.44 V), 0.025 ohm. Each motor gives Q_h = 0.0405349 N m on
    0.0405349 / 0.0103797 + 0.5 = 4.40522 A at duty Omega_h / top, so the pack carries I V = 4 x 562.742
    x 14.8 x 4.40522 / 1000 = 146.757 W: I = (16.44 - sqrt(16.44^2 - 4 x 0.025 x 146.757)) / 0.05 =
    9.0514 A, V = 16.2137 V, top 1000 x 16.2137 / 14.8 = 1095.52 rad/s, hover command 562.742 / 1095.52
    = 0.51368. Held for 2 s it hovers: the 2 s drain 9 x 2 / 10800 = 0.17 % of the charge."""
    v = with_pack(capacity_ah=3.0, r_ohm=0.025, charge=0.9)
    start = plant.hover_state(v, 10.0)
    assert start.pack_current_a == pytest.approx(9.0514, abs=1e-4)
    u = hover_command(v)
    assert u == pytest.approx(0.51368, abs=1e-5)
    end = run(v, start, (u,) * 4, 2.0)
    assert abs(end.pos_ned_m[2] - start.pos_ned_m[2]) < 0.01
    assert end.pack_current_a == pytest.approx(9.0514, abs=0.01)
    assert 0.9 - end.charge == pytest.approx(9.0514 * 2.0 / 10800.0, rel=1e-3)


def test_the_sim_plant_starts_trimmed_on_the_pack_and_hovers():
    v = with_pack(capacity_ah=3.0, r_ohm=0.025, charge=0.9)
    sim = SimPlant(v, rate_hz=500.0, n_steps=500, seed=1, disturbance=DisturbanceSpec(), altitude_m=10.0)
    for _ in range(500):
        sim.advance(sim.first_command)
    assert sim.state.pos_ned_m[2] == pytest.approx(-10.0, abs=0.01)
    assert sim.state.charge < 0.9


def test_without_a_pack_the_supply_is_ideal_and_the_charge_stays():
    v = dataclasses.replace(IDEAL, motor=MOTOR)
    end = run(v, spinning(v, 1000.0, 1.0), FULL, 0.1)
    assert end.rotor_speed_rad_s[0] == pytest.approx(1000.0, abs=1e-9)
    assert end.charge == 1.0
    # 4 motors at duty 1 giving 1.28e-7 x 1000^2 = 0.128 N m: 4 x (0.128 / 0.0103797 + 0.5) = 51.33 A.
    assert end.pack_current_a == pytest.approx(51.33, abs=0.01)


@pytest.mark.parametrize("build, says", [
    (lambda: dataclasses.replace(IDEAL, battery=BatterySpec(4, 3.0, 0.02, 1.0)), "needs the motor"),
    (lambda: dataclasses.replace(IDEAL, motor=MOTOR, rotor_inertia_kg_m2=0.0), "rotor_inertia_kg_m2 > 0"),
    (lambda: MotorSpec(920.0, 0.5, 0.5, False), "must exceed no_load_current_a"),
    (lambda: BatterySpec(4, 0.0, 0.02, 1.0), "capacity_ah > 0"),
])
def test_a_motor_or_pack_that_cannot_work_is_refused(build, says):
    with pytest.raises(ValueError, match=says):
        build()
