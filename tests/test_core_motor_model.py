"""The controller's rotor model: the torque the ESO is told acts over each interval (autopilot/motor_model.py)."""

from __future__ import annotations

import math

import pytest

from autopilot.motor_model import MotorModel, MotorModelConfig
from autopilot.vehicle import Vehicle

VEHICLE = Vehicle()
T_MAX_N = VEHICLE.rotor_thrust_max_n
DT_S = 0.002
TAU_S = 0.02  # ten samples, so one time constant lands on a sample
THRUST_TOL_N = 1e-9
HOVER = (0.6, 0.6, 0.6, 0.6)


def thrust_of(u: float) -> float:
    return T_MAX_N * u * u


def test_instant_rotors_deliver_the_commanded_thrust_over_the_whole_interval():
    model = MotorModel(MotorModelConfig(tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    step = (0.9, 0.3, 0.6, 0.6)
    _, thrusts, _ = model.command(step, DT_S)
    assert thrusts == pytest.approx(tuple(thrust_of(u) for u in step), abs=THRUST_TOL_N)


def test_instant_rotors_pass_the_command_through_unchanged():
    model = MotorModel(MotorModelConfig(tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    cmd, _, react = model.command((0.9, 0.3, 0.6, 0.6), DT_S)
    assert cmd == (0.9, 0.3, 0.6, 0.6)
    assert react == 0.0  # no spin-up reaction without a lag


def test_lagged_rotors_reach_63_percent_of_a_speed_step_after_one_time_constant():
    model = MotorModel(MotorModelConfig(tau_s=TAU_S), T_MAX_N)
    model.reset((0.0, 0.0, 0.0, 0.0))
    n = round(TAU_S / DT_S)
    for _ in range(n):
        _, thrusts, _ = model.command((1.0, 1.0, 1.0, 1.0), DT_S)
    speed_before, speed_after = 1.0 - math.exp(-(n - 1) / n), 1.0 - math.exp(-1.0)
    # The last interval's mean thrust lies between the thrusts at its two ends.
    assert all(thrust_of(speed_before) < t < thrust_of(speed_after) for t in thrusts)


def test_command_delay_shifts_the_acting_thrust_by_whole_samples():
    delay = 2
    model = MotorModel(MotorModelConfig(tau_s=0.0, delay_steps=delay), T_MAX_N)
    model.reset(HOVER)
    commands = [(0.1, 0.2, 0.3, 0.4), (0.5, 0.5, 0.5, 0.5), (0.7, 0.7, 0.7, 0.7), (0.2, 0.2, 0.2, 0.2)]
    acting = [model.command(c, DT_S)[1] for c in commands]
    assert acting[0] == pytest.approx((thrust_of(0.6),) * 4, abs=THRUST_TOL_N)  # still the pre-delay hover
    assert acting[1] == pytest.approx((thrust_of(0.6),) * 4, abs=THRUST_TOL_N)
    undelayed = MotorModel(MotorModelConfig(tau_s=0.0), T_MAX_N)
    undelayed.reset(HOVER)
    expected = [undelayed.command(c, DT_S)[1] for c in commands]
    assert acting[delay:] == expected[:-delay]


def test_deadbeat_lead_makes_the_modelled_rotors_reach_the_target_in_one_step():
    model = MotorModel(MotorModelConfig(tau_s=0.025, lead_tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    target = (0.62, 0.58, 0.61, 0.6)
    cmd, _, _ = model.command(target, DT_S)
    assert cmd[0] > target[0] and cmd[1] < target[1]  # the command overshoots to beat the lag
    cmd, thrusts, _ = model.command(target, DT_S)  # already there: hold
    assert cmd == pytest.approx(target, abs=1e-12)
    assert thrusts == pytest.approx(tuple(thrust_of(u) for u in target), abs=THRUST_TOL_N)


def test_lead_command_is_clipped_to_the_unit_range():
    model = MotorModel(MotorModelConfig(tau_s=0.025, lead_tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    cmd, _, _ = model.command((1.0, 0.0, 1.0, 0.0), DT_S)
    assert all(0.0 <= u <= 1.0 for u in cmd)


def test_reachable_thrust_brackets_the_current_rotor_thrust_with_a_deadbeat_lead():
    model = MotorModel(MotorModelConfig(tau_s=0.025, lead_tau_s=0.0), T_MAX_N)
    model.reset(HOVER)
    lo, hi = model.reachable_thrust_n(DT_S)
    assert all(0.0 <= a < thrust_of(0.6) < b <= T_MAX_N for a, b in zip(lo, hi))
