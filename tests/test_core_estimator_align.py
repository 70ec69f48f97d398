"""The attitude estimator against rotor vibration, its alignment at rest and the arming check that waits for it
(autopilot/core/estimator.py, autopilot/core/accel_lowpass.py, autopilot/commander/arming.py). Pure: no sockets."""

from __future__ import annotations

import math
import random

import pytest

from autopilot.commander.arming import arming_refusal
from autopilot.core.accel_lowpass import lowpass_coefficients
from autopilot.core.estimator import Estimator
from autopilot.core.frames import QUAT_IDENTITY, q_from_euler, q_rotate_inv, tilt_rad
from autopilot.params.bind import commander_config
from autopilot.params.build import estimator_gains
from autopilot.params.defs import PARAM_DEFS
from autopilot.params.registry import ParamRegistry
from autopilot.params.vehicle_file import load_vehicle
from sitl.paths import REPO

G = 9.81
GAINS = estimator_gains(G)  # the flight defaults: a 10 Hz accel low-pass, 0.2 s window, 10 1/s at rest
DT_S = 0.002
LEVEL_ACCEL = (0.0, 0.0, -G)
ANGLE_TOL_RAD = 1e-9
VIB_TONES_HZ = (90.0, 180.0, 300.0)  # rotor, blade pass, and a tone above Nyquist (aliases to 200 Hz at 500 Hz)
VIB_AMP_M_S2 = 10.0  # per tone and axis: +-30 m/s^2 per axis when the three peak together
VIB_SEED = 7
TIGHT_DEG = 1.0


def accel_at_rest(q) -> tuple[float, float, float]:
    """What an accelerometer reads at rest with attitude q: -g (down) seen in the body."""
    return q_rotate_inv(q, (0.0, 0.0, -G))


def vibration(seed: int = VIB_SEED):
    """Rotor-synchronous vibration, sampled at 500 Hz: sample k -> (vx, vy, vz), random phases per tone and axis."""
    rng = random.Random(seed)
    phases = [[rng.uniform(0.0, 2.0 * math.pi) for _ in VIB_TONES_HZ] for _ in range(3)]
    w = [2.0 * math.pi * f * DT_S for f in VIB_TONES_HZ]

    def at(k: int) -> tuple[float, float, float]:
        return tuple(sum(VIB_AMP_M_S2 * math.sin(wj * k + p) for wj, p in zip(w, ph, strict=True))
                     for ph in phases)  # type: ignore[return-value]
    return at


def tilt_error_deg(truth, q) -> float:
    """The angle between the true and the estimated down: tilt only, yaw ignored."""
    tw, tx, ty, tz = truth
    w, x, y, z = q
    # Body z seen in the world: the third column of R(q).
    t = (2.0 * (tx * tz + tw * ty), 2.0 * (ty * tz - tw * tx), 1.0 - 2.0 * (tx * tx + ty * ty))
    e = (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))
    c = t[0] * e[0] + t[1] * e[1] + t[2] * e[2]
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def test_the_accel_low_pass_keeps_one_percent_of_a_90_hz_tone_and_a_tenth_of_that_near_nyquist():
    # Worked value: |H| of the 10 Hz second-order Butterworth (bilinear, prewarped) at 500 Hz.
    b0, a1, a2 = lowpass_coefficients(GAINS.accel_cutoff_hz, DT_S)
    assert b0 * 4.0 == pytest.approx(1.0 + a1 + a2, rel=1e-12)  # unit gain at DC

    def gain(f_hz):
        z = complex(math.cos(2 * math.pi * f_hz * DT_S), -math.sin(2 * math.pi * f_hz * DT_S))  # z^-1
        return abs(b0 * (1 + z) ** 2 / (1 + a1 * z + a2 * z * z))
    assert gain(10.0) == pytest.approx(math.sqrt(0.5), rel=1e-9)  # -3 dB at the cutoff
    assert gain(90.0) == pytest.approx(0.0098, abs=5e-5)
    assert gain(200.0) < 0.0005


def test_a_vehicle_at_rest_with_30_m_s2_of_rotor_vibration_aligns_within_1_deg_and_stays_there():
    truth = q_from_euler(math.radians(4.0), math.radians(-3.0), 0.0)
    a0 = accel_at_rest(truth)
    vib = vibration()
    peak = max(abs(c) for k in range(5000) for c in vib(k))
    assert peak > 25.0  # the vibration is as large as stated (a single raw sample: up to ~10 deg off)
    est = Estimator(GAINS)
    aligned_k = None
    worst = 0.0
    for k in range(round(11.0 / DT_S)):
        v = vib(k)
        est.update((0.0, 0.0, 0.0), (a0[0] + v[0], a0[1] + v[1], a0[2] + v[2]), None, DT_S, True)
        if aligned_k is None and est.tilt_aligned:
            aligned_k = k
        if aligned_k is not None:
            worst = max(worst, tilt_error_deg(truth, est.q))
    assert aligned_k is not None and aligned_k * DT_S < 1.0
    assert (k - aligned_k) * DT_S > 10.0
    assert worst < TIGHT_DEG
    assert est.tilt_aligned


def test_vibration_in_hover_after_a_fast_spin_moves_the_tilt_by_less_than_1_deg():
    # Hover, level: the accelerometer reads the thrust along body z plus the vibration. 2 s of yaw at
    # 20 rad/s (gated off, the tilt unchanged), then the gate reopens with the vibration still on.
    vib = vibration()
    est = Estimator(GAINS)
    est.reset_attitude(QUAT_IDENTITY)
    n = round(2.0 / DT_S)
    for k in range(n):
        v = vib(k)
        est.update((0.0, 0.0, 20.0), (v[0], v[1], -G + v[2]), None, DT_S)
        assert not est.accel_trusted
    assert tilt_rad(est.q) < 1e-9
    worst = 0.0
    trusted = 0
    for k in range(n, 2 * n):
        v = vib(k)
        est.update((0.0, 0.0, 0.0), (v[0], v[1], -G + v[2]), None, DT_S)
        worst = max(worst, math.degrees(tilt_rad(est.q)))
        trusted += est.accel_trusted
    # The correction ran: the filtered |a| is within the trust band from the first still sample on (the raw
    # one was within it for 4 % of them, so the raw gate let through only the samples that happened to fit).
    assert trusted == n
    assert worst < TIGHT_DEG


def test_the_initial_tilt_is_the_mean_of_the_alignment_window_not_one_noisy_sample():
    # White noise of 0.5 m/s^2: one sample is up to ~3 sigma / g = 8 deg off; the mean of 100 samples
    # (0.2 s at 500 Hz) is off by about 0.5 / 10 / g = 0.3 deg at most.
    rng = random.Random(3)
    truth = q_from_euler(math.radians(8.0), math.radians(5.0), 0.0)
    a0 = accel_at_rest(truth)
    est = Estimator(GAINS)
    window = round(GAINS.align_window_s / DT_S)
    first = None
    for k in range(window):
        a = tuple(c + rng.gauss(0.0, 0.5) for c in a0)
        est.update((0.0, 0.0, 0.0), a, None, DT_S, True)
        if k == 0:
            first = tilt_error_deg(truth, est.q)
    assert first is not None and first > 1.0  # a single sample of this noise is degrees off
    assert tilt_error_deg(truth, est.q) < 0.5
    assert not est.tilt_aligned  # the window is over, the hold not yet


def test_a_tilted_vehicle_at_rest_aligns_with_the_fast_gain_and_only_then_is_tilt_aligned():
    truth = q_from_euler(math.radians(10.0), 0.0, 0.0)
    a = accel_at_rest(truth)
    est = Estimator(GAINS)
    k = 0
    while not est.tilt_aligned:
        est.update((0.0, 0.0, 0.0), a, None, DT_S, True)
        k += 1
        assert k * DT_S < 1.0
    assert tilt_error_deg(truth, est.q) < 0.5
    # A 10 deg error injected: the estimate level, the accelerometer still 10 deg. reset_attitude marks an
    # airborne start aligned; the first sample at rest that disagrees withdraws it.
    est.reset_attitude(QUAT_IDENTITY)
    assert est.tilt_aligned
    est.update((0.0, 0.0, 0.0), a, None, DT_S, True)
    assert not est.tilt_aligned
    t_half_deg = None
    k = 1
    while not est.tilt_aligned:
        assert tilt_error_deg(truth, est.q) < 10.0 + 1e-9
        est.update((0.0, 0.0, 0.0), a, None, DT_S, True)
        k += 1
        if t_half_deg is None and tilt_error_deg(truth, est.q) < 0.5:
            t_half_deg = k * DT_S
        assert k * DT_S < 1.0
    # 10 -> 0.5 deg at 10 1/s: ln(20) / 10 = 0.30 s; aligned once within 1 deg for the 0.1 s hold after.
    assert t_half_deg is not None and t_half_deg == pytest.approx(math.log(20.0) / GAINS.rest_gain_1_s, abs=0.03)
    assert tilt_error_deg(truth, est.q) < 0.5


def test_with_the_motors_on_the_slow_gain_corrects_and_tilt_aligned_is_left_as_it_was():
    est = Estimator(GAINS)
    est.reset_attitude(QUAT_IDENTITY)
    a = accel_at_rest(q_from_euler(math.radians(10.0), 0.0, 0.0))
    for _ in range(round(1.0 / DT_S)):
        est.update((0.0, 0.0, 0.0), a, None, DT_S)
    assert est.tilt_aligned  # in flight the accelerometer is not gravity: no verdict
    # 0.2 1/s faded in over 1 s: about 0.1 rad of the 10 deg corrected in the first second.
    assert math.degrees(tilt_rad(est.q)) == pytest.approx(10.0 * (1.0 - math.exp(-0.1)), abs=0.1)


def test_noise_of_the_realistic_imu_aligns_a_level_vehicle_in_well_under_a_second():
    # config/vehicle.yaml and vehicle_noisy.yaml: 0.05 m/s^2 accel and 0.003 rad/s gyro white noise.
    rng = random.Random(11)
    est = Estimator(GAINS)
    k = 0
    while not est.tilt_aligned:
        est.update(tuple(rng.gauss(0.0, 0.003) for _ in range(3)),
                   tuple(c + rng.gauss(0.0, 0.05) for c in LEVEL_ACCEL), None, DT_S, True)
        k += 1
        assert k * DT_S < 0.5
    # Window 0.2 s (100 samples), then the hold 0.1 s (50), which starts on the sample that ends the window.
    assert k == round(GAINS.align_window_s / DT_S) + round(GAINS.align_hold_s / DT_S) - 1


def test_arming_is_refused_with_a_reason_until_the_tilt_estimate_is_aligned():
    cfg = commander_config(ParamRegistry(PARAM_DEFS), load_vehicle(REPO / "config" / "vehicle_ideal.yaml"), 500.0)
    assert arming_refusal(cfg, True, QUAT_IDENTITY, "", False, False) == "Arming denied: attitude estimate not aligned"
    assert arming_refusal(cfg, True, QUAT_IDENTITY, "", False, True) == ""
    assert arming_refusal(cfg, False, QUAT_IDENTITY, "", False, False) == "Arming denied: no fresh IMU data"


def test_lost_samples_do_not_keep_a_vehicle_at_rest_from_aligning():
    # A lossy link: one step in ten is 4 ms (a lost sample), so dt and the low-pass's coefficients keep
    # changing. A filter at rest stays at rest through them (direct form I), so the check passes as on a clean
    # link: after the window and the hold, in simulated time.
    rng = random.Random(1)
    est = Estimator(GAINS)
    t = 0.0
    while not est.tilt_aligned:
        dt = 2 * DT_S if rng.random() < 0.1 else DT_S
        t += dt
        est.update((0.0, 0.0, 0.0), LEVEL_ACCEL, None, dt, True)
        assert t < 0.5
    assert t == pytest.approx(GAINS.align_window_s + GAINS.align_hold_s, abs=2 * DT_S)
    assert tilt_rad(est.q) < ANGLE_TOL_RAD
