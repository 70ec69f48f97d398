"""Thrust effectiveness (autopilot/core/thrust_scale.py) and its use by the flight core: pure, no sockets."""

from __future__ import annotations

import dataclasses
import math
import random

import pytest

from autopilot.core.thrust_scale import SCALE_LIMITS, ThrustScale
from autopilot.params.vehicle_file import default_vehicle

DT_S = 0.002
MASS_KG, G = 1.033, 9.81
# Rotor commands whose max - min is 0, 0.05 and 0.5.
EVEN, SPREAD_005, SPREAD_05 = (0.5, 0.5, 0.5, 0.5), (0.5, 0.55, 0.5, 0.5), (0.3, 0.8, 0.5, 0.5)


def quad(total_n: float) -> tuple[float, float, float, float]:
    return (0.25 * total_n,) * 4


def fly(true_scale: float, seconds: float, vibration_m_s2: float = 0.0, seed: int = 1) -> ThrustScale:
    """Hover-ish thrust with a slow swing; the accelerometer reads true_scale x the modelled thrust over m."""
    est = ThrustScale(MASS_KG, G)
    rng = random.Random(seed)
    t_prev = 0.0
    for k in range(int(seconds / DT_S)):
        t = k * DT_S
        az = -true_scale * t_prev / MASS_KG + vibration_m_s2 * math.sin(2 * math.pi * 90.0 * t) \
            + 0.05 * rng.gauss(0.0, 1.0)
        est.update(az if k else math.nan, DT_S)
        t_prev = MASS_KG * G * (1.0 + 0.5 * math.sin(2 * math.pi * 1.5 * t))
        est.push_thrust(quad(t_prev), SPREAD_005)
    return est


@pytest.mark.parametrize("true_scale", [0.8, 1.0, 1.15])
def test_the_scale_is_found_in_a_tenth_of_a_second_through_vibration(true_scale):
    # 0.1 s in, the prior still holds a sixth of a 20 % mismatch back; after 1 s the vibration's residue is left
    assert abs(fly(true_scale, 0.1, vibration_m_s2=10.0).scale - true_scale) < 0.035
    assert abs(fly(true_scale, 1.0, vibration_m_s2=10.0).scale - true_scale) < 0.01


def test_idle_a_flip_and_its_differential_are_left_out_and_wild_values_clamped():
    est = ThrustScale(MASS_KG, G)
    for _ in range(500):  # idle on the ground: 0.1 m g modelled, the accelerometer sees gravity
        est.push_thrust(quad(0.1 * MASS_KG * G), EVEN)
        est.update(-G, DT_S)
    for _ in range(500):  # a flip: 0.8 g measured for 1 g modelled, but turning, or the rotors told apart
        est.push_thrust(quad(MASS_KG * G), EVEN)
        est.update(-0.8 * G, DT_S, (0.0, 26.0, 0.0))
        est.push_thrust(quad(MASS_KG * G), SPREAD_05)
        est.update(-0.8 * G, DT_S)
    assert est.scale == 1.0
    for _ in range(500):  # a rotor failure or a mount gone: the accelerometer says 5x
        est.push_thrust(quad(MASS_KG * G), EVEN)
        est.update(-5.0 * G, DT_S)
    assert est.scale == SCALE_LIMITS[1]
    est.reset()
    assert est.scale == 1.0


def test_the_core_divides_the_collective_by_the_scale():
    from autopilot.core.flight_core import ImuInput, RefKind, Setpoint, ThrustKind
    from autopilot.params.build import build_core
    from autopilot.params.controller import ControllerConfig

    v = default_vehicle()
    outs = {}
    for en in (False, True):
        core = build_core("adrc", v, dataclasses.replace(ControllerConfig(), hover_thrust_est=en))
        core.reset_motors((0.6, 0.6, 0.6, 0.6))
        sp = Setpoint(ref=RefKind.ATTITUDE, thrust=ThrustKind.DIRECT, thrust_n=v.mass_kg * v.gravity_m_s2,
                      clear_of_ground=True)
        az = -v.gravity_m_s2
        for _ in range(500):  # rotors 20 % weaker than modelled: the accelerometer reads 0.8 of the thrust sent
            out = core.step(ImuInput((0.0, 0.0, 0.0), (0.0, 0.0, az)), sp, DT_S)
            az = -0.8 * out.allocation.thrust_n / v.mass_kg
        outs[en] = out.allocation.thrust_n
        assert out.thrust_sp_n == pytest.approx(v.mass_kg * v.gravity_m_s2)  # what the mode asked, unscaled
    assert outs[True] == pytest.approx(outs[False] / 0.8, rel=0.02)
