"""The controller's rotor model: the torque the ESO is told acts over each interval (autopilot/core/motor_model.py)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from autopilot.core.motor_model import MotorModel, MotorModelConfig
from autopilot.params.vehicle_file import default_vehicle

VEHICLE = default_vehicle()
# Instant, undelayed, unled rotors without spin-up reaction; each test says what it changes.
BASE = MotorModelConfig(tau_s=0.0, delay_steps=0, lead_tau_s=None, rotor_inertia_kg_m2=0.0,
                        rotor_speed_max_rad_s=1000.0, torque_coef_m=0.0, yaw_filter_scale=2.0)


def motor_config(**changes: object) -> MotorModelConfig:
    return dataclasses.replace(BASE, **changes)  # type: ignore[arg-type]
T_MAX_N = VEHICLE.rotor_thrust_max_n
DT_S = 0.002
TAU_S = 0.02  # ten samples, so one time constant lands on a sample
THRUST_TOL_N = 1e-9
HOVER = (0.6, 0.6, 0.6, 0.6)


def thrust_of(u: float) -> float:
    return T_MAX_N * u * u


def test_instant_rotors_deliver_the_commanded_thrust_over_the_whole_interval():
    model = MotorModel(motor_config(tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    step = (0.9, 0.3, 0.6, 0.6)
    _, thrusts, _ = model.command(step, DT_S)
    assert thrusts == pytest.approx(tuple(thrust_of(u) for u in step), abs=THRUST_TOL_N)


def test_instant_rotors_pass_the_command_through_unchanged():
    model = MotorModel(motor_config(tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    cmd, _, react = model.command((0.9, 0.3, 0.6, 0.6), DT_S)
    assert cmd == (0.9, 0.3, 0.6, 0.6)
    assert react == 0.0  # no spin-up reaction without a lag


def test_lagged_rotors_reach_63_percent_of_a_speed_step_after_one_time_constant():
    model = MotorModel(motor_config(tau_s=TAU_S), T_MAX_N)
    model.reset((0.0, 0.0, 0.0, 0.0))
    n = round(TAU_S / DT_S)
    for _ in range(n):
        _, thrusts, _ = model.command((1.0, 1.0, 1.0, 1.0), DT_S)
    speed_before, speed_after = 1.0 - math.exp(-(n - 1) / n), 1.0 - math.exp(-1.0)
    # The last interval's mean thrust lies between the thrusts at its two ends.
    assert all(thrust_of(speed_before) < t < thrust_of(speed_after) for t in thrusts)


def test_command_delay_shifts_the_acting_thrust_by_whole_samples():
    delay = 2
    model = MotorModel(motor_config(tau_s=0.0, delay_steps=delay), T_MAX_N)
    model.reset(HOVER)
    commands = [(0.1, 0.2, 0.3, 0.4), (0.5, 0.5, 0.5, 0.5), (0.7, 0.7, 0.7, 0.7), (0.2, 0.2, 0.2, 0.2)]
    acting = [model.command(c, DT_S)[1] for c in commands]
    assert acting[0] == pytest.approx((thrust_of(0.6),) * 4, abs=THRUST_TOL_N)  # still the pre-delay hover
    assert acting[1] == pytest.approx((thrust_of(0.6),) * 4, abs=THRUST_TOL_N)
    undelayed = MotorModel(motor_config(tau_s=0.0), T_MAX_N)
    undelayed.reset(HOVER)
    expected = [undelayed.command(c, DT_S)[1] for c in commands]
    assert acting[delay:] == expected[:-delay]


def test_deadbeat_lead_makes_the_modelled_rotors_reach_the_target_in_one_step():
    model = MotorModel(motor_config(tau_s=0.025, lead_tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    target = (0.62, 0.58, 0.61, 0.6)
    cmd, _, _ = model.command(target, DT_S)
    assert cmd[0] > target[0] and cmd[1] < target[1]  # the command overshoots to beat the lag
    cmd, thrusts, _ = model.command(target, DT_S)  # already there: hold
    assert cmd == pytest.approx(target, abs=1e-12)
    assert thrusts == pytest.approx(tuple(thrust_of(u) for u in target), abs=THRUST_TOL_N)


def test_lead_command_is_clipped_to_the_unit_range():
    model = MotorModel(motor_config(tau_s=0.025, lead_tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    cmd, _, _ = model.command((1.0, 0.0, 1.0, 0.0), DT_S)
    assert all(0.0 <= u <= 1.0 for u in cmd)


def test_reachable_thrust_brackets_the_current_rotor_thrust_with_a_deadbeat_lead():
    model = MotorModel(motor_config(tau_s=0.025, lead_tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    lo, hi = model.reachable_thrust_n(DT_S)
    assert all(0.0 <= a < thrust_of(0.6) < b <= T_MAX_N for a, b in zip(lo, hi))


YAW = motor_config(tau_s=0.025, lead_tau_s=0.0, rotor_inertia_kg_m2=VEHICLE.rotor_inertia_kg_m2,
                       rotor_speed_max_rad_s=VEHICLE.rotor_speed_max_rad_s, torque_coef_m=VEHICLE.torque_coef_m)


def reaction_time_constant_s(speeds: tuple[float, ...]) -> float:
    """T_r: drag plus spin-up reaction of a yaw share is (1 + T_r s) times its drag (motor_model docstring)."""
    return (VEHICLE.rotor_inertia_kg_m2 * VEHICLE.rotor_speed_max_rad_s * sum(1.0 / m for m in speeds)
            / (8.0 * VEHICLE.torque_coef_m * T_MAX_N))


def test_the_yaw_share_is_slowed_to_k_times_the_reaction_time_constant_at_the_modelled_speeds():
    model = MotorModel(YAW, T_MAX_N)
    model.reset(HOVER)
    tr = reaction_time_constant_s(HOVER)
    assert tr > 4 * YAW.tau_s  # the reaction, not the motor lag, sets the pace
    assert model.yaw_share_alpha(DT_S) == pytest.approx(1.0 - math.exp(-DT_S / (YAW.yaw_filter_scale * tr)))
    slow = (0.3, 0.3, 0.3, 0.3)  # slower rotors: a thrust change needs a larger speed change
    model.reset(slow)
    assert model.yaw_share_alpha(DT_S) == pytest.approx(
        1.0 - math.exp(-DT_S / (YAW.yaw_filter_scale * reaction_time_constant_s(slow))))


def test_a_drag_plus_reaction_yaw_step_delivers_the_asked_torque_over_k():
    """Linearised at hover: a small yaw share step through the filter, deadbeat rotors (the lead), delivers
    drag + reaction = 1/k of the step at first, rising to all of it, never more."""
    model = MotorModel(YAW, T_MAX_N)
    model.reset(HOVER)
    a = model.yaw_share_alpha(DT_S)
    k_m, m0 = VEHICLE.torque_coef_m, HOVER[0]
    drag_per_speed = 2.0 * k_m * T_MAX_N * m0  # d(k_m sum s_i T_i) / d(sum s_i m_i), T_i = T_max m_i^2
    react_per_speed_rate = VEHICLE.rotor_inertia_kg_m2 * VEHICLE.rotor_speed_max_rad_s
    ask, share, speed = 0.01, 0.0, 0.0
    delivered = []
    for _ in range(2000):
        share += a * (ask - share)
        new_speed = share / drag_per_speed
        delivered.append(drag_per_speed * new_speed + react_per_speed_rate * (new_speed - speed) / DT_S)
        speed = new_speed
    assert delivered[0] == pytest.approx(ask / YAW.yaw_filter_scale, rel=0.02)
    assert all(d <= ask * (1 + 1e-9) for d in delivered) and delivered[-1] == pytest.approx(ask, rel=0.01)


def test_rotors_without_reaction_torque_take_half_the_yaw_share_through_a_10_ms_low_pass():
    """Item 3b: drag-only yaw through a lag; led or not, whatever the lag (a tau_m filter made a limit cycle)."""
    for cfg in (motor_config(tau_s=0.025, lead_tau_s=0.0), motor_config(tau_s=0.025), motor_config(tau_s=0.08)):
        m = MotorModel(cfg, T_MAX_N)
        assert m.yaw_share_alpha(DT_S) == pytest.approx(1.0 - math.exp(-DT_S / 0.01))
        assert m.yaw_gain == 0.5  # 1 / yaw_filter_scale
    reacting = MotorModel(YAW, T_MAX_N)
    reacting.yaw_share_alpha(DT_S)
    assert reacting.yaw_gain == 1.0  # the reaction's own (1 + T_r s) against 1 / (1 + k T_r s) halves it
    instant = MotorModel(motor_config(tau_s=0.0, rotor_inertia_kg_m2=2e-5, torque_coef_m=0.016), T_MAX_N)
    assert instant.yaw_share_alpha(DT_S) == 1.0 and instant.yaw_gain == 1.0  # no lag: nothing to slow
    stopped = MotorModel(YAW, T_MAX_N)
    stopped.reset((0.0, 0.0, 0.0, 0.0))
    assert 0.0 < stopped.yaw_share_alpha(DT_S) < 1.0  # the speed floor: a stopped rotor does not freeze yaw
