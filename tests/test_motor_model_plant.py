"""The plant's rotors with a real motor and ESC: spin-up limited by torque, spin-down by drag or brake
(sitl/plant/motor.py), against hand-worked values.

The vehicle is the default one (k_f 8e-6 N s^2, k_m 0.016 m, J_r 2e-5 kg m^2, tau_m 25 ms, 1000 rad/s at
command 1) with a 2212-class motor: Kv 920 rpm/V, I_max 20 A, I0 0.5 A. Worked once, used throughout:

    Kt      = 60 / (2 pi 920)            = 0.0103797 N m/A
    Q_max   = Kt (20 - 0.5)              = 0.202404 N m
    k_drag  = k_m k_f = 0.016 x 8e-6     = 1.28e-7 N m s^2      (Q_drag = k_drag Omega^2)
    k_drag / J_r                         = 0.0064 1/rad
    hover   Omega_h = sqrt(m g / 4 k_f) = sqrt(1.033 x 9.81 / 3.2e-5) = 562.742 rad/s,
            Q_drag(Omega_h) = 1.28e-7 x 316,679 = 0.0405349 N m
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from autopilot.core.frames import cross
from autopilot.core.motor_model import MotorModel, MotorModelConfig
from autopilot.core.vehicle import MotorSpec
from autopilot.params.vehicle_file import default_vehicle, load_vehicle
from sitl.paths import CONFIG
from sitl.plant import dynamics as plant
from sitl.plant.state import PlantState
from sitl.plant.zeta import total_disturbance_nm

IDEAL = default_vehicle()
MOTOR = MotorSpec(kv_rpm_v=920.0, current_max_a=20.0, no_load_current_a=0.5, esc_brake=False)
REAL = dataclasses.replace(IDEAL, motor=MOTOR)
BRAKING = dataclasses.replace(IDEAL, motor=dataclasses.replace(MOTOR, esc_brake=True))
NO_TORQUE = (0.0, 0.0, 0.0)
DT_S = 0.002
TINY_DT_S = 1e-6  # one short sub-step: the measured acceleration is the one at the start
J_R = 2e-5
Q_MAX_NM = 0.202404  # Kt (I_max - I0)
K_DRAG = 1.28e-7  # k_m k_f
OMEGA_HOVER = 562.742
SPIN_UP_FROM_REST = 10_120.2  # Q_max / J_r = 0.202404 / 2e-5, rad/s^2 (the lag alone asks 1000 / 0.025 = 40,000)
SPIN_UP_FROM_HOVER = 8_093.4  # (0.202404 - 0.0405349) / 2e-5 (the lag asks (1000 - 562.742) / 0.025 = 17,490)
COAST_FROM_TOP = -6_400.0  # -Q_drag(1000) / J_r = -1.28e-7 x 1e6 / 2e-5 (the lag asks -40,000)
BRAKE_FROM_TOP = -16_520.2  # -(Q_max + Q_drag(1000)) / J_r = -(0.202404 + 0.128) / 2e-5


def spinning(vehicle, speed: float) -> PlantState:
    """High up and still, all four rotors at ``speed``."""
    return dataclasses.replace(plant.hover_state(vehicle, 50.0), rotor_speed_rad_s=(speed,) * 4)


def run(vehicle, state: PlantState, cmd, seconds: float) -> PlantState:
    for _ in range(round(seconds / DT_S)):
        state = plant.step(vehicle, state, cmd, NO_TORQUE, DT_S)
    return state


def accel_at_start(vehicle, speed: float, command: float) -> float:
    end = plant.step(vehicle, spinning(vehicle, speed), (command,) * 4, NO_TORQUE, TINY_DT_S, substeps=1)
    return (end.rotor_speed_rad_s[0] - speed) / TINY_DT_S


def test_spin_up_from_rest_is_limited_to_the_motor_torque_over_the_rotor_inertia():
    assert accel_at_start(REAL, 0.0, 1.0) == pytest.approx(SPIN_UP_FROM_REST, rel=1e-5)
    assert accel_at_start(IDEAL, 0.0, 1.0) == pytest.approx(40_000.0, rel=1e-3)


def test_spin_up_from_hover_leaves_the_motor_torque_less_the_propeller_drag():
    assert accel_at_start(REAL, OMEGA_HOVER, 1.0) == pytest.approx(SPIN_UP_FROM_HOVER, rel=1e-4)


def test_a_limited_spin_up_follows_the_torque_limited_rotor_in_closed_form():
    """J_r dOmega/dt = Q_max - k_drag Omega^2 from rest: Omega = W tanh(t / T), with
    W = sqrt(Q_max / k_drag) = sqrt(0.202404 / 1.28e-7) = 1257.49 rad/s and
    T = J_r / sqrt(Q_max k_drag) = 2e-5 / 1.60960e-4 = 0.124256 s. At 50 ms, 1257.49 tanh(0.402397) =
    480.36 rad/s, still limited (the lag takes over near 867 rad/s, where 40 (1000 - Omega) =
    10,120 - 0.0064 Omega^2); the idealised rotor is at 1000 (1 - e^-2) = 864.66 rad/s."""
    assert run(REAL, spinning(REAL, 0.0), (1.0,) * 4, 0.05).rotor_speed_rad_s[0] == pytest.approx(480.36, abs=0.01)
    assert run(IDEAL, spinning(IDEAL, 0.0), (1.0,) * 4, 0.05).rotor_speed_rad_s[0] == pytest.approx(864.66, abs=0.01)


def test_without_a_lag_the_rotor_spins_up_at_its_torque_limit_and_stops_at_the_command():
    """tau_m 0 (a scenario's motor_lag: false): the ESC asks for command 1 at once, the rotor follows
    W tanh(t / T) as above (480.36 rad/s at 50 ms) until it reaches 1000 rad/s at T atanh(1000 / 1257.49) =
    0.13488 s, then holds it (the drag there, 0.128 N m, is within Q_max)."""
    instant = dataclasses.replace(REAL, motor_time_constant_s=0.0)
    assert accel_at_start(instant, 0.0, 1.0) == pytest.approx(SPIN_UP_FROM_REST, rel=1e-5)
    state = spinning(instant, 0.0)
    assert run(instant, state, (1.0,) * 4, 0.05).rotor_speed_rad_s[0] == pytest.approx(480.36, abs=0.01)
    assert run(instant, state, (1.0,) * 4, 0.134).rotor_speed_rad_s[0] < 1000.0
    for seconds in (0.136, 0.3):
        assert run(instant, state, (1.0,) * 4, seconds).rotor_speed_rad_s == (1000.0,) * 4


def test_without_braking_a_rotor_spins_down_on_its_drag_alone():
    assert accel_at_start(REAL, 1000.0, 0.0) == pytest.approx(COAST_FROM_TOP, rel=1e-5)


def test_a_coasting_rotor_follows_the_drag_law_in_closed_form():
    """dOmega/dt = -(k_drag / J_r) Omega^2 = -0.0064 Omega^2: Omega = Omega_0 / (1 + 0.0064 Omega_0 t);
    from 1000 rad/s after 0.1 s, 1000 / (1 + 0.64) = 609.756 rad/s (the idealised rotor: 1000 e^-4 = 18.3)."""
    assert run(REAL, spinning(REAL, 1000.0), (0.0,) * 4, 0.1).rotor_speed_rad_s[0] == pytest.approx(609.756, abs=1e-3)


def test_a_braking_esc_adds_its_torque_limit_against_the_spin():
    """dOmega/dt = -(a + b Omega^2), a = Q_max / J_r = 10,120.2, b = 0.0064: Omega = W tan(atan(Omega_0 / W)
    - s t), W = sqrt(a / b) = 1257.49, s = sqrt(a b) = 8.04793 1/s; from 1000 after 10 ms: 1257.49
    tan(0.671739 - 0.080479) = 844.42 rad/s (coasting: 1000 / 1.064 = 939.85). It brakes down to 264.2
    rad/s, where the lag's 40 Omega asks for less (40 Omega = a + b Omega^2)."""
    assert accel_at_start(BRAKING, 1000.0, 0.0) == pytest.approx(BRAKE_FROM_TOP, rel=1e-5)
    assert run(BRAKING, spinning(BRAKING, 1000.0), (0.0,) * 4, 0.01).rotor_speed_rad_s[0] == \
        pytest.approx(844.42, abs=0.01)
    assert run(REAL, spinning(REAL, 1000.0), (0.0,) * 4, 0.01).rotor_speed_rad_s[0] == pytest.approx(939.85, abs=0.01)
    # Braking never drives the rotor backwards: it settles on the command, here 0.
    assert run(BRAKING, spinning(BRAKING, 1000.0), (0.0,) * 4, 0.5).rotor_speed_rad_s[0] == pytest.approx(0.0, abs=1e-3)


def test_small_signals_keep_the_idealised_first_order_response_bit_for_bit():
    """From hover to command 0.6: the lag asks (600 - 562.742) / 0.025 = 1490 rad/s^2, Q = 2e-5 x 1490 +
    0.0405 = 0.070 N m, a third of Q_max: the motor's plant is the idealised one, bit for bit."""
    cmd = (0.6, 0.61, 0.6, 0.59)
    real = run(REAL, plant.hover_state(REAL, 50.0), cmd, 0.2)
    ideal = run(IDEAL, plant.hover_state(IDEAL, 50.0), cmd, 0.2)
    assert dataclasses.replace(real, pack_current_a=0.0) == ideal
    assert real.rotor_speed_rad_s[0] == pytest.approx(600.0 - 37.258 * math.exp(-8.0), abs=1e-3)


def test_the_body_feels_the_reaction_of_the_limited_acceleration():
    """Rotor 1 (CCW) alone from rest to command 1: J_r dOmega/dt = Q_max = 0.2024 N m about +z, yaw
    acceleration 0.2024 / J_zz = 0.2024 / 0.010 = 20.24 rad/s^2 (the idealised rotor: 2e-5 x 40,000 / 0.010 = 80)."""
    still = spinning(REAL, 0.0)
    end = plant.step(REAL, still, (1.0, 0.0, 0.0, 0.0), NO_TORQUE, TINY_DT_S, substeps=1)
    assert end.rate_rad_s[2] / TINY_DT_S == pytest.approx(20.24, rel=1e-3)
    assert total_disturbance_nm(REAL, still, NO_TORQUE, (1.0, 0.0, 0.0, 0.0)) == \
        pytest.approx((0.0, 0.0, Q_MAX_NM), rel=1e-5)
    assert total_disturbance_nm(IDEAL, still, NO_TORQUE, (1.0, 0.0, 0.0, 0.0))[2] == pytest.approx(0.8)


def test_total_disturbance_holds_the_limited_reaction_and_matches_the_body_acceleration():
    """zeta_z = J_r sum(s_i dOmega_i/dt) + xi_z (J_xx = J_yy: no gyroscopic z term), rotor 1 (CCW) spun up
    from 300 rad/s to command 1, limited: (0.202404 - 1.28e-7 x 300^2) / 2e-5 = 9544.2 rad/s^2; rotor 3
    (CW) coasting from 700 toward 500: -1.28e-7 x 700^2 / 2e-5 = -3136; rotors 2 and 4 held at 500.
    zeta_z = 2e-5 x (9544.2 + 3136) + 0.005 = 0.258604 N m. And J w_dot = tau_rotors + zeta on every axis."""
    cmd = (1.0, 0.5, 0.5, 0.5)
    speeds = (300.0, 500.0, 700.0, 500.0)
    ext = (0.01, -0.02, 0.005)
    state = dataclasses.replace(plant.hover_state(REAL, 50.0), rate_rad_s=(2.0, -3.0, 1.5), rotor_speed_rad_s=speeds)
    zeta = total_disturbance_nm(REAL, state, ext, cmd)
    assert zeta[2] == pytest.approx(0.258604, abs=1e-6)
    tau = [0.0, 0.0, 0.0]
    for r, w, s in zip(REAL.rotor_positions_m(), speeds, REAL.rotor_yaw_signs()):
        t = REAL.thrust_coef_n_s2 * w * w
        arm = cross(r, (0.0, 0.0, -t))
        tau = [tau[0] + arm[0], tau[1] + arm[1], tau[2] + arm[2] + s * REAL.torque_coef_m * t]
    h = 1e-7
    end = plant.step(REAL, state, cmd, ext, h, substeps=1)
    for axis in range(3):
        j_wdot = REAL.inertia_kg_m2[axis] * (end.rate_rad_s[axis] - state.rate_rad_s[axis]) / h
        assert j_wdot == pytest.approx(tau[axis] + zeta[axis], rel=1e-4, abs=1e-7)


def test_the_deadbeat_lead_command_spins_up_no_faster_than_the_motor_torque_allows():
    """Acceptance (issue 12): the controller's motor model with a deadbeat lead (lead_tau_s 0) asks its
    rotors for 0.9 from rest and commands 1 (0 + 13.0 x 0.9, clipped; 13.0 = 1 / (1 - e^-0.08)) until its
    model reaches the target. The idealised rotor answers at 1000 (1 - e^-0.08) / 0.002 = 38,442 rad/s^2
    in the first step (40,000 at its start); the motor's rotor at no more than (Q_max - Q_drag(Omega)) / J_r
    at the speed each step starts from, 10,120 rad/s^2 from rest."""
    cfg = MotorModelConfig(tau_s=0.025, delay_steps=0, lead_tau_s=0.0, rotor_inertia_kg_m2=J_R,
                           rotor_speed_max_rad_s=1000.0, torque_coef_m=0.016, yaw_filter_scale=2.0)
    peaks = {}
    for name, vehicle in (("ideal", IDEAL), ("real", REAL)):
        model = MotorModel(cfg, IDEAL.rotor_thrust_max_n)
        model.reset((0.0,) * 4)
        state = spinning(vehicle, 0.0)
        peak, commands = 0.0, []
        for _ in range(100):
            cmd, _, _ = model.command((0.9,) * 4, DT_S)
            commands.append(cmd[0])
            before = state.rotor_speed_rad_s[0]
            state = plant.step(vehicle, state, cmd, NO_TORQUE, DT_S)
            accel = (state.rotor_speed_rad_s[0] - before) / DT_S
            if vehicle is REAL:
                assert accel <= (Q_MAX_NM - K_DRAG * before * before) / J_R + 1.0
            peak = max(peak, accel)
        assert commands[0] == 1.0
        peaks[name] = peak
    assert peaks["ideal"] == pytest.approx(38_442.0, abs=1.0)
    assert peaks["real"] == pytest.approx(SPIN_UP_FROM_REST, rel=1e-3)


@pytest.mark.parametrize("vehicle_file", ["vehicle_ideal.yaml", "vehicle.yaml"])
def test_the_step_s_zeta_is_the_total_disturbance_at_its_start(vehicle_file):
    """``step_zeta`` reads zeta off the step's own start (rotor accelerations, H_r); it must be
    ``total_disturbance_nm`` at that state, through commands that drive the rotors to their torque limits
    (bang-bang), while the body turns, with a battery sagging on the realistic profile."""
    vehicle = load_vehicle(CONFIG / vehicle_file)
    state = dataclasses.replace(plant.hover_state(vehicle, 50.0), rate_rad_s=(8.0, -5.0, 2.0))
    ext = (0.02, -0.01, 0.004)
    for k in range(200):
        cmd = (1.0, 0.0, 1.0, 0.0) if (k // 15) % 2 else (0.1, 0.9, 0.3, 0.7)
        reference = total_disturbance_nm(vehicle, state, ext, cmd)
        state, zeta = plant.step_zeta(vehicle, state, cmd, ext, DT_S)
        assert zeta == pytest.approx(reference, rel=1e-9, abs=1e-12)
