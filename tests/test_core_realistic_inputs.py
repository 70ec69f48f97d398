"""The flight core's realistic-vehicle inputs against worked values: pure, no sockets.

The motor model's torque-limited reach and its following of ESC-reported speeds
(autopilot/core/motor_model.py items 4 and 5), the rotor-lag fit to the reports and the multiple-model lag
estimate from torque and rate (autopilot/core/lag_estimator.py), the ESC_STATUS decoder
(autopilot/mavlink/codec.py).
"""

from __future__ import annotations

import dataclasses
import math
import random

import pytest

from autopilot.core.gyro_filter import lowpass_coefficients
from autopilot.core.lag_estimator import LagEstimator, RotorLagFit
from autopilot.core.motor_model import MotorModel, MotorModelConfig
from autopilot.mavlink.codec import decode_esc_status
from sitl.server.hil_messages import HilCodec

DT_S = 0.002
W_MAX = 1000.0
J_R = 2.0e-5
Q_MAX = 0.2  # N m
K_DRAG = 0.016 * 8.0e-6  # k_m k_f
T_MAX_N = 8.0


def limited(tau_s: float = 0.025, lead: float | None = 0.0, brake: bool = True, rpm_delay: int = 1) -> MotorModel:
    cfg = MotorModelConfig(tau_s=tau_s, delay_steps=0, lead_tau_s=lead, rotor_inertia_kg_m2=J_R,
                           rotor_speed_max_rad_s=W_MAX, torque_coef_m=0.016, yaw_filter_scale=2.0,
                           motor_torque_max_nm=Q_MAX, drag_torque_coef=K_DRAG, esc_brake=brake,
                           rpm_delay_steps=rpm_delay)
    return MotorModel(cfg, T_MAX_N)


def test_a_led_step_asks_for_no_more_than_the_motor_torque_can_drive() -> None:
    model = limited()
    model.reset((0.5, 0.5, 0.5, 0.5))
    cmd, _, _ = model.command((1.0, 0.5, 0.0, 0.5), DT_S)
    a = 1.0 - math.exp(-DT_S / 0.025)
    drag = K_DRAG * W_MAX * DT_S / J_R * 0.25  # k_drag Omega^2 dt / J_r, as a fraction, at m = 0.5
    up = Q_MAX * DT_S / (J_R * W_MAX)  # 0.02 of full speed per step at 0.2 N m
    # Rotor 1 spins up at (Q_max - drag) / J_r, rotor 3 brakes at (Q_max + drag) / J_r: the command is the lag's
    # command that reaches exactly there, not 1 and 0.
    assert cmd[0] == pytest.approx(0.5 + (up - drag) / a, rel=1e-12)
    assert cmd[2] == pytest.approx(0.5 - (up + drag) / a, rel=1e-12)
    assert cmd[1] == 0.5 and cmd[3] == 0.5
    lo, hi = model.plan(DT_S)[0]
    n1 = 0.5 + up - drag  # the allocator's next bound: the reach from the model's new speed, not from 0.5
    reach = n1 + up - K_DRAG * W_MAX * DT_S / J_R * n1 * n1
    assert hi[0] == pytest.approx(T_MAX_N * min(reach, n1 * (1.0 - a) + a) ** 2, rel=1e-12)


def test_without_braking_a_rotor_only_coasts_down_on_its_drag() -> None:
    model = limited(brake=False)
    model.reset((0.5, 0.5, 0.5, 0.5))
    cmd, _, _ = model.command((0.5, 0.5, 0.0, 0.5), DT_S)
    a = 1.0 - math.exp(-DT_S / 0.025)
    assert cmd[2] == pytest.approx(0.5 - (K_DRAG * W_MAX * DT_S / J_R * 0.25) / a, rel=1e-12)


def test_a_report_one_sample_old_moves_the_model_by_its_miss_of_what_the_model_said_then() -> None:
    # No torque limit and the deadbeat lead: the allocator's lower bound is then T_max (m (1 - a))^2, which
    # shows the model's speeds m.
    model = limited(lead=0.0)
    model = MotorModel(dataclasses.replace(model.cfg, motor_torque_max_nm=0.0), T_MAX_N)
    model.reset((0.5, 0.5, 0.5, 0.5))
    a = 1.0 - math.exp(-DT_S / 0.025)

    def speeds() -> tuple[float, ...]:
        return tuple(math.sqrt(lo / T_MAX_N) / (1.0 - a) for lo in model.plan(DT_S)[0][0])

    model.command((0.5 + 0.1 / a, 0.5 + 0.1 / a, 0.5 + 0.1 / a, 0.5 + 0.1 / a), DT_S, lead=False)
    m1 = 0.6  # the model says 0.6 now, having said 0.5 a step ago
    assert speeds() == pytest.approx((m1,) * 4, abs=1e-12)
    frac = model.observe_rad_s((510.0, 500.0, 490.0, 500.0))  # the rotors were at these a step ago
    assert frac == (0.51, 0.5, 0.49, 0.5)
    assert speeds() == pytest.approx((m1 + 0.01, m1, m1 - 0.01, m1), abs=1e-12)
    assert model.observe_rad_s((math.nan, 0.0, 0.0, 0.0)) is None  # a non-finite report is ignored
    assert speeds() == pytest.approx((m1 + 0.01, m1, m1 - 0.01, m1), abs=1e-12)


@pytest.mark.parametrize("tau_s", [0.015, 0.05])
def test_the_rpm_fit_finds_a_first_order_rotors_lag_and_ignores_a_steady_hover(tau_s: float) -> None:
    fit = RotorLagFit(delay_steps=1)
    a = 1.0 - math.exp(-DT_S / tau_s)
    speed = [0.52] * 4  # at rest at the steady command on the pack: 1.04 x 0.5 (a transient would excite the fit)
    reports = []
    for k in range(2000):
        steady = k < 1000
        cmd = tuple(0.5 if steady else 0.5 + 0.05 * math.sin(0.05 * k + i) for i in range(4))
        reports.append(tuple(speed))  # the report of now is the speed a step ago (delay 1)
        report = reports[-2] if len(reports) > 1 else reports[-1]
        if k % 2:  # as the flight core: every other report, and the one before it when the fit is due
            if fit.due:
                fit.stash(report, 1.0)  # type: ignore[arg-type]
        else:
            out = fit.update(report, DT_S)  # type: ignore[arg-type]
            if steady:
                assert out is None  # no excitation: no lag, however the quantisation falls
        fit.push_command(cmd)  # type: ignore[arg-type]
        speed = [s + a * (1.04 * c - s) for s, c in zip(speed, cmd)]  # a pack 4 % above nominal
    assert fit.tau_s == pytest.approx(tau_s, rel=0.02)


@pytest.mark.parametrize("cutoff_hz", [25.0, 0.0])  # 0: the gyro low-pass off, its pass-through (1, 0, 0, 0, 0)
def test_the_multiple_model_estimate_picks_the_lag_the_rate_shows(cutoff_hz: float) -> None:
    lp = lowpass_coefficients(cutoff_hz, 1.0 / DT_S)
    j = (0.00653, 0.00653, 0.01)
    est = LagEstimator(j, prior_s=0.025)
    est.retune(DT_S, lp)
    true_tau = 0.05
    a = 1.0 - math.exp(-DT_S / true_tau)
    acting, w, b0, b1, b2, a1, a2 = 0.0, 0.0, *lp
    x1 = x2 = y1 = y2 = 0.0
    for k in range(1500):
        torque = 0.3 * math.copysign(1.0, math.sin(2.0 * math.pi * 3.0 * k * DT_S))  # 3 Hz square wave
        w += DT_S * acting / j[1]
        y = b0 * w + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2  # the gyro through the same low-pass
        x2, x1, y2, y1 = x1, w, y1, y
        est.update((0.0, y, 0.0))
        est.push_torque((0.0, torque, 0.0))
        acting += a * (torque - acting)
    assert est.lag_s == pytest.approx(true_tau, abs=0.006)


def collective_flight(true_tau: float, commands, seed: int = 1) -> LagEstimator:  # type: ignore[no-untyped-def]
    """A LagEstimator told 25 ms flown on rotors of ``true_tau`` by ``commands(k)`` (four fractions): the
    accelerometer z reads -k sum r^2 (r the rotors as the commands before the last left them, the timing
    thrust_lag.py compares), plus white noise of 0.2 m/s^2 (four times config/vehicle.yaml's) and a 180 Hz
    tone of 6 m/s^2 (the blade-pass tones along z there: 3 m/s^2 per rotor at hover); the gyro reads
    nothing (roll and pitch give no evidence)."""
    lp = lowpass_coefficients(25.0, 1.0 / DT_S)
    est = LagEstimator((0.00653, 0.00653, 0.01), prior_s=0.025)
    est.retune(DT_S, lp)
    a = 1.0 - math.exp(-DT_S / true_tau)
    rng = random.Random(seed)
    rotors = list(commands(0))
    before = list(rotors)
    for k in range(1000):
        accel_z = -9.0 * sum(r * r for r in before) - 0.2 * rng.gauss(0.0, 1.0) + 6.0 * math.sin(
            2.0 * math.pi * 180.0 * k * DT_S)
        est.update((0.0, 0.0, 0.0), accel_z)
        u = commands(k)
        est.push_motors(u)
        before = list(rotors)
        rotors = [r + a * (c - r) for r, c in zip(rotors, u)]
    return est


@pytest.mark.parametrize("true_tau", [0.04, 0.05])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_collective_channel_reads_the_lag_off_a_climb(true_tau: float, seed: int) -> None:
    """A hover at 0.52 and a climb at 0.75 from 1 s, as before the paper's flip: the lag is read off the climb."""
    est = collective_flight(true_tau, lambda k: (0.52,) * 4 if k < 500 else (0.75,) * 4, seed)
    assert est.lag_s == pytest.approx(true_tau, abs=0.006)


def test_the_collective_channel_waits_in_a_hover_and_ignores_a_differential_move() -> None:
    hover = collective_flight(0.05, lambda k: (0.52, 0.521, 0.519, 0.52))
    assert hover.lag_s == 0.025
    # A flip's torque: the rotors told 0.4 apart, the collective unchanged (their limits would bend it).
    flip = collective_flight(0.05, lambda k: (0.52,) * 4 if k < 500 else (0.8, 0.3, 0.8, 0.3)[::1 - 2 * (k // 50 % 2)])
    assert flip.lag_s == 0.025


def test_esc_status_from_the_sitl_decodes_on_the_fast_path_and_garbage_does_not() -> None:
    frame = HilCodec().esc_status(2_000_000, (5000, 0, 15000, 7))
    assert decode_esc_status(frame) == (2_000_000, 0, (5000, 0, 15000, 7))
    assert decode_esc_status(frame[:-1]) is None
    assert decode_esc_status(frame[:-2] + bytes((frame[-2] ^ 1, frame[-1]))) is None
