"""Issue 14 item 3: a flip is checked against the vehicle before it starts, and watched while it turns."""

from __future__ import annotations

import dataclasses
import math

import pytest

from autopilot.core.estimator import Estimator
from autopilot.core.flip import DOUBLE_FLIP
from autopilot.core.flip_fit import COMPLETE_RAD, RotationWatch, check_flip_fits, gap_trust_s, lowest_height_m
from autopilot.core.flip_runner import FlipRefused
from autopilot.core.frames import QUAT_IDENTITY, q_angle_rad, q_error, q_from_euler
from autopilot.core.reference import ReferenceGenerator
from autopilot.params.build import estimator_gains
from autopilot.params.vehicle_file import load_vehicle
from sitl.paths import CONFIG

G = 9.81
PAPER = load_vehicle(CONFIG / "vehicle.yaml")
PAPER_ACCEL = tuple(t / j for t, j in zip(PAPER.torque_bounds_nm(), PAPER.inertia_kg_m2))
PAPER_THRUST_MG = 4.0 * PAPER.rotor_thrust_max_n / (PAPER.mass_kg * G)  # 32 N / 10.13 N = 3.158


def test_the_paper_s_double_flip_fits_the_paper_vehicle():
    """26 rad/s in 0.2 s: 130 rad/s^2 of pitch's 2.546 N m / 0.00653 kg m^2 = 389.8 (at most 70 %: 272.9)."""
    assert PAPER_ACCEL[1] == pytest.approx(389.8, abs=0.1)
    check_flip_fits(DOUBLE_FLIP, PAPER_ACCEL, 2.0, G, PAPER_THRUST_MG)


def test_a_ramp_past_the_axis_s_authority_is_refused_with_the_numbers():
    """The RotorPy trial's flip: 15 rad/s in 0.3 s, 50 rad/s^2, on an axis of 68 rad/s^2 (70 %: 47.6)."""
    spec = dataclasses.replace(DOUBLE_FLIP, turns=1.0, rate_max_rad_s=15.0, ramp_up_s=0.3, ramp_down_s=0.3,
                               top_s=None)
    with pytest.raises(FlipRefused, match=r"needs 50 rad/s\^2 on axis p, more than 70% of the 68"):
        check_flip_fits(spec, (68.0, 68.0, 20.0), 10.0, G, 2.0)
    check_flip_fits(spec, (72.0, 72.0, 20.0), 10.0, G, 2.0)  # 50 <= 0.7 x 72 = 50.4


def test_the_lowest_height_of_the_paper_flip_is_its_start():
    """Climb 0.5 s at 0.8 g: 3.924 m/s up and 0.981 m higher; 0.6833 s of free fall: +0.391 m, 2.779 m/s down;
    stopped at (3.158 - 1) g / 2 = 10.58 m/s^2: 0.365 m. Lowest: the start itself."""
    assert lowest_height_m(DOUBLE_FLIP, 5.0, G, PAPER_THRUST_MG) == pytest.approx(5.0)


def test_a_flip_without_a_climb_is_refused_where_its_fall_would_reach_the_ground():
    """At 1 g there is no climb: 0.68332 s of free fall (eq 14's two 0.2 s ramps and 0.28332 s at the top)
    drops 2.2903 m to 6.7034 m/s, stopped at 10.584 m/s^2 in 2.1228 m: 4.4131 m below the start. From 5 m the
    lowest point is 0.59 m, under the 1 m clearance; from 6 m it is 1.59 m."""
    spec = dataclasses.replace(DOUBLE_FLIP, thrust_elevation=1.0)
    assert lowest_height_m(spec, 5.0, G, PAPER_THRUST_MG) == pytest.approx(5.0 - 4.4131, abs=1e-3)
    with pytest.raises(FlipRefused, match="would fall to 0.6 m"):
        check_flip_fits(spec, PAPER_ACCEL, 5.0, G, PAPER_THRUST_MG)
    check_flip_fits(spec, PAPER_ACCEL, 6.0, G, PAPER_THRUST_MG)


@pytest.mark.parametrize("turns", [2.0, -1.0])
def test_the_rotation_watch_flags_30_deg_beyond_the_command_and_completes_within_10(turns: float):
    spec = dataclasses.replace(DOUBLE_FLIP, turns=turns, top_s=None)
    watch = RotationWatch(spec)
    step = math.copysign(math.radians(1.0), turns)
    for _ in range(round(abs(turns) * 360) - 11):
        watch.update((0.0, step / 0.002, 0.0), 0.002)
    assert not watch.within and not watch.over  # 11 deg short
    for _ in range(2):
        watch.update((0.0, step / 0.002, 0.0), 0.002)
    assert watch.within  # 9 deg short
    for _ in range(38):
        watch.update((0.0, step / 0.002, 0.0), 0.002)
    assert not watch.within and not watch.over  # 29 deg over
    for _ in range(2):
        watch.update((0.0, step / 0.002, 0.0), 0.002)
    assert watch.over  # 31 deg over
    assert watch.text() == f"{math.copysign(abs(turns) * 360 + 31, turns):+.0f} of {turns * 360:+.0f} deg"


# --- a gap in the IMU samples (the plant flies on with its last command) -----------------------------------------

STEP_S = 0.002
GAP_S = 0.040  # 20 samples missing: twice the longest control step (DT_MAX_SAMPLES 10 at 500 Hz)
CLAMPED_S = 0.020


def test_across_a_gap_the_watch_counts_the_trapezoid_of_the_rates_either_side():
    """A held command's torque is constant: the rate ramps through the gap, here 26 -> 21.2 rad/s at -120 rad/s^2
    over 40 ms, 0.944 rad; the trapezoid counts exactly that, the rate after the gap alone 0.848."""
    watch = RotationWatch(DOUBLE_FLIP)
    watch.update((0.0, 21.2, 0.0), GAP_S, (0.0, 26.0, 0.0))
    assert watch.rotated_rad == pytest.approx(0.5 * (26.0 + 21.2) * GAP_S, abs=1e-12)


def test_a_flip_flies_on_through_a_gap_its_count_is_good_for_to_10_deg():
    """a T^2 / 4 <= 10 deg: on the shipped vehicles' pitch (389.8 rad/s^2) 42.3 ms, inside COM_IMU_LOSS_T's 50."""
    t = gap_trust_s(PAPER_ACCEL[1])
    assert t == pytest.approx(0.0423, abs=1e-4)
    assert PAPER_ACCEL[1] * t * t / 4.0 == pytest.approx(COMPLETE_RAD)
    assert gap_trust_s(68.0) > gap_trust_s(PAPER_ACCEL[1])  # less authority: the rate can stray less in a gap
    assert gap_trust_s(0.0) == math.inf


def test_across_a_gap_the_attitude_estimate_and_q_d_turn_through_all_the_sensor_time():
    """TOP of the double flip, 26 rad/s on pitch, the vehicle turning as commanded through a 40 ms gap: the
    estimate and the reference given the gap's sensor time both turn 26 x 0.3 s; clamped to a 20 ms step
    they would both fall 0.52 rad (30 deg) behind the vehicle, and agree with each other, so nothing saw it."""
    w = (0.0, 26.0, 0.0)
    est = Estimator(estimator_gains(G))
    est.reset_attitude(QUAT_IDENTITY)
    ref = ReferenceGenerator()  # at rest: its first step turns at the mean of 0 and 26 rad/s, 0.026 rad
    turned_s = 0.0
    for _ in range(131):  # 0.262 s of samples, then the gap
        est.update(w, (0.0, 0.0, 0.0), None, STEP_S)
        ref.rate_step(w, (0.0, 0.0, 0.0), STEP_S)
        turned_s += STEP_S
    est.update(w, (0.0, 0.0, 0.0), None, CLAMPED_S, elapsed_s=GAP_S)
    ref.rate_step(w, (0.0, 0.0, 0.0), GAP_S)
    turned_s += GAP_S
    truth = q_from_euler(0.0, 26.0 * turned_s, 0.0)
    assert q_angle_rad(q_error(truth, est.q)) < 1e-9
    assert q_angle_rad(q_error(q_from_euler(0.0, 26.0 * turned_s - 0.026, 0.0), ref.q_d)) < 1e-9
    clamped = Estimator(estimator_gains(G))
    clamped.reset_attitude(QUAT_IDENTITY)
    for _ in range(131):
        clamped.update(w, (0.0, 0.0, 0.0), None, STEP_S)
    clamped.update(w, (0.0, 0.0, 0.0), None, CLAMPED_S)
    assert q_angle_rad(q_error(truth, clamped.q)) == pytest.approx(26.0 * (GAP_S - CLAMPED_S), abs=1e-9)
