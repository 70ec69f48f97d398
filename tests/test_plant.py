"""Behaviour of the pure SITL plant (sitl/plant/dynamics.py, paper eq 6)."""

from __future__ import annotations

import dataclasses
import math
import random

import pytest

from autopilot.core.frames import cross, norm, q_from_euler, q_norm, q_rotate
from autopilot.params.vehicle_file import default_vehicle
from sitl.plant import dynamics as plant
from sitl.plant.rotors import hover_command
from sitl.plant.state import PlantState, model_for
from sitl.plant.zeta import total_disturbance_nm

VEHICLE = default_vehicle()
DT_S = 0.002  # 500 Hz, the default loop rate
ALTITUDE_M = 50.0
NO_TORQUE = (0.0, 0.0, 0.0)
STOPPED = (0.0, 0.0, 0.0, 0.0)
G = VEHICLE.gravity_m_s2


def run(vehicle, state: PlantState, cmd, seconds: float, ext=NO_TORQUE, dt_s: float = DT_S) -> PlantState:
    for _ in range(round(seconds / dt_s)):
        state = plant.step(vehicle, state, cmd, ext, dt_s)
    return state


def airborne_still(vehicle=VEHICLE, rate=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0)) -> PlantState:
    """High up, rotors stopped: only what the test applies acts on the body."""
    return dataclasses.replace(plant.hover_state(vehicle, ALTITUDE_M, q), rate_rad_s=rate, rotor_speed_rad_s=STOPPED)


def test_hover_state_with_hover_command_stays_put_for_2_s():
    start = plant.hover_state(VEHICLE, 10.0)
    u = hover_command(VEHICLE)
    end = run(VEHICLE, start, (u, u, u, u), 2.0)
    drift = norm(tuple(a - b for a, b in zip(end.pos_ned_m, start.pos_ned_m)))
    assert drift < 1e-3
    assert end.t_s == pytest.approx(2.0)
    assert not end.on_ground


def test_hover_command_spins_rotors_at_hover_speed():
    w = hover_command(VEHICLE) * VEHICLE.rotor_speed_max_rad_s
    assert 4 * VEHICLE.thrust_coef_n_s2 * w * w == pytest.approx(VEHICLE.mass_kg * G)


def test_free_fall_with_zero_command_follows_half_g_t_squared():
    end = run(VEHICLE, airborne_still(), STOPPED, 1.0)
    assert end.pos_ned_m[2] == pytest.approx(-ALTITUDE_M + 0.5 * G, abs=1e-9)
    assert end.vel_ned_m_s[2] == pytest.approx(G, abs=1e-9)
    assert plant.specific_force_body_m_s2(VEHICLE, end) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_resting_on_ground_with_zero_command_stays_at_rest_reading_minus_g():
    end = run(VEHICLE, plant.ground_state(VEHICLE), STOPPED, 1.0)
    assert end.on_ground
    assert end.pos_ned_m == (0.0, 0.0, 0.0)
    assert end.vel_ned_m_s == (0.0, 0.0, 0.0)
    assert end.rate_rad_s == (0.0, 0.0, 0.0)
    assert plant.specific_force_body_m_s2(VEHICLE, end) == pytest.approx((0.0, 0.0, -G))


def test_thrust_below_weight_on_ground_stays_put_and_above_weight_lifts_off():
    u = hover_command(VEHICLE)
    below = run(VEHICLE, plant.ground_state(VEHICLE), (0.95 * u,) * 4, 0.5)
    assert below.on_ground and below.pos_ned_m[2] == 0.0
    above = run(VEHICLE, plant.ground_state(VEHICLE), (1.2 * u,) * 4, 0.5)
    assert not above.on_ground and above.pos_ned_m[2] < -0.05 and above.vel_ned_m_s[2] < 0.0


def test_falling_vehicle_never_sinks_below_ground_and_comes_to_rest():
    state = dataclasses.replace(airborne_still(rate=(0.0, 0.5, 0.0)), pos_ned_m=(0.0, 0.0, -1.0))
    for _ in range(500):
        state = plant.step(VEHICLE, state, STOPPED, NO_TORQUE, DT_S)
        assert state.pos_ned_m[2] <= 0.0
    assert state.on_ground
    assert state.vel_ned_m_s == (0.0, 0.0, 0.0) and state.rate_rad_s == (0.0, 0.0, 0.0)


def test_specific_force_in_hover_is_minus_g_along_body_z():
    assert plant.specific_force_body_m_s2(VEHICLE, plant.hover_state(VEHICLE, 5.0)) == pytest.approx((0.0, 0.0, -G))


def test_external_torque_from_rest_gives_angular_acceleration_tau_over_j():
    ext = (0.01, -0.02, 0.03)
    dt_s = 1e-4  # short, so the second-order w x Jw coupling stays below the tolerance
    end = plant.step(VEHICLE, airborne_still(), STOPPED, ext, dt_s)
    for axis in range(3):
        accel = end.rate_rad_s[axis] / dt_s
        assert accel == pytest.approx(ext[axis] / VEHICLE.inertia_kg_m2[axis], rel=1e-6)


def test_torque_free_spin_about_non_principal_axis_conserves_momentum_and_energy():
    vehicle = dataclasses.replace(default_vehicle(), inertia_kg_m2=(0.005, 0.008, 0.012))
    j = vehicle.inertia_kg_m2
    state = airborne_still(vehicle, rate=(3.0, 8.0, -2.0))

    def momentum_world(s: PlantState):
        return q_rotate(s.q, tuple(ji * wi for ji, wi in zip(j, s.rate_rad_s)))

    def energy(s: PlantState) -> float:
        return 0.5 * sum(ji * wi * wi for ji, wi in zip(j, s.rate_rad_s))

    h0, e0 = momentum_world(state), energy(state)
    end = run(vehicle, state, STOPPED, 1.0)
    assert end.rate_rad_s != pytest.approx(state.rate_rad_s, abs=0.1)  # it really tumbled
    assert abs(norm(momentum_world(end)) / norm(h0) - 1.0) < 1e-6
    assert norm(tuple(a - b for a, b in zip(momentum_world(end), h0))) / norm(h0) < 1e-6
    assert abs(energy(end) / e0 - 1.0) < 1e-6


def test_rotor_speed_reaches_63_percent_of_a_step_after_one_time_constant():
    tau = VEHICLE.motor_time_constant_s
    end = run(VEHICLE, airborne_still(), (0.5,) * 4, tau, dt_s=tau / 25)
    target = 0.5 * VEHICLE.rotor_speed_max_rad_s
    for w in end.rotor_speed_rad_s:
        assert w / target == pytest.approx(1.0 - math.exp(-1.0), abs=1e-9)


def test_zero_time_constant_motors_follow_the_command_at_once():
    vehicle = dataclasses.replace(default_vehicle(), motor_time_constant_s=0.0)
    cmd = (0.1, 0.2, 0.3, 0.4)
    end = plant.step(vehicle, airborne_still(vehicle), cmd, NO_TORQUE, DT_S)
    assert end.rotor_speed_rad_s == pytest.approx(tuple(u * vehicle.rotor_speed_max_rad_s for u in cmd))


def test_quaternion_stays_unit_under_random_aggressive_commands():
    rng = random.Random(7)
    state = plant.hover_state(VEHICLE, 200.0, q_from_euler(0.3, -0.2, 1.0))
    for _ in range(1000):
        cmd = tuple(rng.random() for _ in range(4))
        ext = tuple(rng.uniform(-0.05, 0.05) for _ in range(3))
        state = plant.step(VEHICLE, state, cmd, ext, DT_S)
        assert abs(q_norm(state.q) - 1.0) < 1e-12
    assert norm(state.rate_rad_s) > 1.0  # the commands did stir it


def test_non_finite_motor_command_and_torque_are_treated_as_zero():
    start = plant.hover_state(VEHICLE, 10.0)
    bad = plant.step(VEHICLE, start, (math.nan, math.inf, -math.inf, math.nan), (math.nan, math.inf, 0.0), DT_S)
    zero = plant.step(VEHICLE, start, STOPPED, NO_TORQUE, DT_S)
    assert bad == zero
    assert all(math.isfinite(x) for x in bad.pos_ned_m + bad.vel_ned_m_s + bad.q + bad.rate_rad_s)


def test_commands_outside_0_1_are_clipped():
    start = plant.hover_state(VEHICLE, 10.0)
    assert plant.step(VEHICLE, start, (2.0, -1.0, 1.5, -0.5), NO_TORQUE, DT_S) == \
        plant.step(VEHICLE, start, (1.0, 0.0, 1.0, 0.0), NO_TORQUE, DT_S)


def _rate_after_extra_thrust_on(rotors: tuple[int, ...]) -> tuple[float, float, float]:
    u = hover_command(VEHICLE)
    cmd = tuple(u + 0.05 if i + 1 in rotors else u for i in range(4))
    return run(VEHICLE, plant.hover_state(VEHICLE, 10.0), cmd, 0.05).rate_rad_s


def test_more_thrust_on_right_rotors_1_4_rolls_left():
    roll, pitch, yaw = _rate_after_extra_thrust_on((1, 4))
    assert roll < -0.1 and abs(pitch) < 1e-9 and abs(yaw) < 1e-9


def test_more_thrust_on_front_rotors_1_3_pitches_nose_up():
    roll, pitch, yaw = _rate_after_extra_thrust_on((1, 3))
    assert pitch > 0.1 and abs(roll) < 1e-9 and abs(yaw) < 1e-9


def test_more_thrust_on_ccw_rotors_1_2_yaws_positive():
    roll, pitch, yaw = _rate_after_extra_thrust_on((1, 2))
    assert yaw > 0.01 and abs(roll) < 1e-9 and abs(pitch) < 1e-9


def test_total_disturbance_matches_the_body_acceleration_the_plant_produces():
    # Instant motors: no rotor-acceleration reaction, so J w_dot = tau_rotors + zeta exactly.
    vehicle = dataclasses.replace(default_vehicle(), motor_time_constant_s=0.0)
    cmd = (0.5, 0.7, 0.4, 0.6)
    speeds = tuple(u * vehicle.rotor_speed_max_rad_s for u in cmd)
    ext = (0.01, -0.02, 0.005)
    state = dataclasses.replace(plant.hover_state(vehicle, 50.0), rate_rad_s=(2.0, -3.0, 1.5), rotor_speed_rad_s=speeds)
    thrusts = [vehicle.thrust_coef_n_s2 * w * w for w in speeds]
    tau = [0.0, 0.0, 0.0]
    for r, t, s in zip(vehicle.rotor_positions_m(), thrusts, vehicle.rotor_yaw_signs()):
        arm = cross(r, (0.0, 0.0, -t))
        tau = [tau[0] + arm[0], tau[1] + arm[1], tau[2] + arm[2] + s * vehicle.torque_coef_m * t]
    zeta = total_disturbance_nm(vehicle, state, ext)
    h = 1e-6
    end = plant.step(vehicle, state, cmd, ext, h, substeps=1)
    for axis in range(3):
        j_wdot = vehicle.inertia_kg_m2[axis] * (end.rate_rad_s[axis] - state.rate_rad_s[axis]) / h
        assert j_wdot == pytest.approx(tau[axis] + zeta[axis], rel=1e-4, abs=1e-7)


def test_rotor_gyroscopic_torque_opposes_w_cross_rotor_momentum():
    speeds = (600.0, 600.0, 0.0, 0.0)  # net CCW spin: momentum along -z
    state = dataclasses.replace(plant.hover_state(VEHICLE, 50.0), rate_rad_s=(1.0, 0.0, 0.0), rotor_speed_rad_s=speeds)
    h_r = (0.0, 0.0, -VEHICLE.rotor_inertia_kg_m2 * 1200.0)
    j_w = tuple(j * w for j, w in zip(VEHICLE.inertia_kg_m2, state.rate_rad_s))
    expected = tuple(-a - b for a, b in zip(cross(state.rate_rad_s, j_w), cross(state.rate_rad_s, h_r)))
    assert total_disturbance_nm(VEHICLE, state, NO_TORQUE) == pytest.approx(expected)
    assert expected[1] < 0.0  # roll rate with CCW momentum precesses nose down


def test_rotor_acceleration_reaction_yaws_with_a_speeding_up_ccw_rotor():
    state = airborne_still()
    zeta = total_disturbance_nm(VEHICLE, state, NO_TORQUE, motor_cmd=(0.5, 0.0, 0.0, 0.0))
    expected = VEHICLE.rotor_inertia_kg_m2 * 0.5 * VEHICLE.rotor_speed_max_rad_s / VEHICLE.motor_time_constant_s
    assert zeta == pytest.approx((0.0, 0.0, expected))


def test_ground_effect_adds_thrust_close_to_the_ground_only():
    vehicle = dataclasses.replace(default_vehicle(), ground_effect=True)
    u = hover_command(vehicle)
    low = plant.step(vehicle, plant.hover_state(vehicle, 0.1), (u,) * 4, NO_TORQUE, DT_S)
    high = plant.step(vehicle, plant.hover_state(vehicle, 20.0), (u,) * 4, NO_TORQUE, DT_S)
    gain = 1.0 / (1.0 - (vehicle.rotor_radius_m / (4 * 0.1)) ** 2)  # Cheeseman-Bennett at h = 0.1 m
    assert low.vel_ned_m_s[2] == pytest.approx(-G * (gain - 1.0) * DT_S, rel=1e-3)  # pushed up
    assert abs(high.vel_ned_m_s[2]) < 1e-6
    assert 1.0 < model_for(vehicle).ground_effect_gain(0.0) <= 1.5


def test_step_accepts_a_precomputed_model_with_the_same_result():
    start = plant.hover_state(VEHICLE, 10.0)
    cmd = (0.6, 0.5, 0.55, 0.62)
    via_model = plant.step(model_for(VEHICLE), start, cmd, NO_TORQUE, DT_S)
    assert via_model == plant.step(VEHICLE, start, cmd, NO_TORQUE, DT_S)


@pytest.mark.parametrize("dt_s, substeps", [(0.0, 4), (-0.001, 4), (math.nan, 4), (0.002, 0)])
def test_step_rejects_a_bad_step_size(dt_s, substeps):
    with pytest.raises(ValueError):
        plant.step(VEHICLE, plant.ground_state(VEHICLE), STOPPED, NO_TORQUE, dt_s, substeps)


def test_hover_state_rejects_non_positive_altitude():
    with pytest.raises(ValueError):
        plant.hover_state(VEHICLE, 0.0)



def test_rk4_substeps_converge_on_a_general_motion():
    # Ground effect, drag, lagging rotors, tumbling and sliding at once: every term is exercised.
    vehicle = dataclasses.replace(default_vehicle(), ground_effect=True, drag_coef_n_s2_m2=0.05,
                                  inertia_kg_m2=(0.005, 0.008, 0.012))
    start = PlantState(0.0, (0.0, 0.0, -0.3), (8.0, -3.0, -0.5), q_from_euler(0.2, -0.3, 0.5),
                       (4.0, -2.0, 3.0), (300.0, 500.0, 400.0, 450.0), False)
    cmd = (0.7, 0.3, 0.5, 0.6)
    fine = start
    for _ in range(25):
        fine = plant.step(vehicle, fine, cmd, (0.01, 0.0, -0.01), DT_S, substeps=32)
    coarse = start
    for _ in range(25):
        coarse = plant.step(vehicle, coarse, cmd, (0.01, 0.0, -0.01), DT_S, substeps=4)
    for a, b in ((coarse.pos_ned_m, fine.pos_ned_m), (coarse.vel_ned_m_s, fine.vel_ned_m_s),
                 (coarse.q, fine.q), (coarse.rate_rad_s, fine.rate_rad_s)):
        assert a == pytest.approx(b, abs=1e-9)
