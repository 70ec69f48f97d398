"""Issue 14 item 2: the rotor layout comes from the vehicle file (autopilot/core/rotor_layout.py).

The allocator, the torque bounds and the flight core's output order follow the file's per-output
positions and spin directions; quad-X in PX4's order is only the default. Judged against sums written
from the positions directly, not against the layout code's own coefficients.
"""

from __future__ import annotations

import dataclasses
import math
import random

import pytest

from autopilot.config.schema import ConfigError, from_mapping
from autopilot.core.allocator import Allocator
from autopilot.core.vehicle import RotorSpec, Vehicle
from autopilot.params.defs import VEHICLE_FIELDS
from autopilot.params.vehicle_defaults import flip_size
from autopilot.params.vehicle_file import default_vehicle, load_vehicle
from sitl.eval.offline import run_offline
from sitl.eval.scenario import load_scenario
from sitl.paths import CONFIG, SCENARIOS

PX4 = load_vehicle(CONFIG / "vehicle_ideal.yaml")
A_M = PX4.arm_length_m / math.sqrt(2.0)
# The same airframe numbered as Betaflight's QUADX (1 rear right, 2 front right, 3 rear left, 4 front left).
BETAFLIGHT = dataclasses.replace(PX4, rotors=(
    RotorSpec((-A_M, A_M, 0.0), "cw"), RotorSpec((A_M, A_M, 0.0), "ccw"),
    RotorSpec((-A_M, -A_M, 0.0), "ccw"), RotorSpec((A_M, -A_M, 0.0), "cw")))
RACER = load_vehicle(CONFIG / "vehicle_racer5.yaml")
TOL = 1e-9


def wrench_of(vehicle: Vehicle, thrusts_out: tuple[float, ...]) -> tuple[float, float, float, float]:
    """Collective and body torque of per-output thrusts, summed from the positions and spins themselves."""
    tx = ty = tz = 0.0
    for (x, y, _), s, t in zip(vehicle.rotor_positions_m(), vehicle.rotor_yaw_signs(), thrusts_out):
        tx, ty, tz = tx - y * t, ty + x * t, tz + s * vehicle.torque_coef_m * t
    return sum(thrusts_out), tx, ty, tz


def out_thrusts(vehicle: Vehicle, cmd_canonical) -> tuple[float, ...]:
    t = vehicle.rotor_thrust_max_n
    return tuple(t * u * u for u in vehicle.layout.to_output(cmd_canonical))


def requests(n: int, seed: int = 7):
    rng = random.Random(seed)
    for _ in range(n):
        yield rng.uniform(0.8, 1.2), (rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.03, 0.03))


def test_without_a_rotor_list_the_layout_is_px4_s_quad_x_in_its_own_order():
    v = default_vehicle()
    assert v.layout.identity
    assert v.rotor_positions_m() == ((A_M, A_M, 0.0), (-A_M, -A_M, 0.0), (A_M, -A_M, 0.0), (-A_M, A_M, 0.0))
    assert v.rotor_yaw_signs() == (1.0, 1.0, -1.0, -1.0)
    t = v.rotor_thrust_max_n
    assert v.torque_bounds_nm() == pytest.approx((2 * A_M * t, 2 * A_M * t, 2 * v.torque_coef_m * t), rel=1e-12)


@pytest.mark.parametrize("vehicle", [PX4, BETAFLIGHT, RACER], ids=["px4-order", "betaflight-order", "racer5"])
def test_unsaturated_requests_are_delivered_exactly_through_the_file_s_positions(vehicle: Vehicle):
    alloc = Allocator(vehicle)
    w = vehicle.hover_thrust_n
    for scale, torque in requests(200):
        a = alloc.allocate(scale * w, torque)
        assert not a.saturated
        got = wrench_of(vehicle, out_thrusts(vehicle, a.motor_cmd))
        assert got == pytest.approx((scale * w, *torque), abs=TOL)
        assert a.torque_nm == pytest.approx(torque, abs=TOL)


def test_betaflight_order_commands_each_physical_rotor_as_px4_order_does():
    """The same rotor at the same place gets the same command whichever output index it is wired to."""
    px4, bf = Allocator(PX4), Allocator(BETAFLIGHT)
    w = PX4.hover_thrust_n
    for scale, torque in requests(100):
        for thrust in (scale * w, 0.2 * w):  # 0.2 w: the flip's collective, where torque priority acts
            big = tuple(30 * x for x in torque)
            for tq in (torque, big):
                by_place = [dict(zip(v.rotor_positions_m(), v.layout.to_output(a.allocate(thrust, tq).motor_cmd)))
                            for v, a in ((PX4, px4), (BETAFLIGHT, bf))]
                for place, cmd in by_place[0].items():
                    assert by_place[1][place] == pytest.approx(cmd, abs=1e-9), (thrust, tq, place)


def test_the_racer_s_wide_frame_has_more_roll_than_pitch_authority():
    """Rotors 100 mm out sideways and 75 mm fore and aft: tau_max = 4 arm T_max / 2 per axis, yaw 2 k_m T_max."""
    t = RACER.rotor_thrust_max_n
    assert not RACER.layout.identity
    assert RACER.torque_bounds_nm() == pytest.approx((2 * 0.10 * t, 2 * 0.075 * t, 2 * 0.022 * t), rel=1e-9)
    alloc = Allocator(RACER)
    for axis in range(3):
        bound = RACER.torque_bounds_nm()[axis]
        within = alloc.allocate(2.0 * t, tuple(0.999 * bound if i == axis else 0.0 for i in range(3)))
        beyond = alloc.allocate(2.0 * t, tuple(1.01 * bound if i == axis else 0.0 for i in range(3)))
        assert not within.saturated and beyond.saturated
        assert beyond.torque_nm[axis] == pytest.approx(bound, rel=1e-9)


def _with_rotors(rotors: list[dict]) -> Vehicle:
    return from_mapping(Vehicle, {"rotors": rotors}, fields=VEHICLE_FIELDS)


@pytest.mark.parametrize("rotors, reason", [
    ([{"position_m": [0.1, 0.1, 0.0], "direction": "ccw"}] * 3, "4 rotors"),
    ([{"position_m": [0.1, 0.1, 0.0], "direction": "ccw"}, {"position_m": [-0.1, -0.1, 0.0], "direction": "ccw"},
      {"position_m": [0.1, -0.1, 0.0], "direction": "ccw"}, {"position_m": [-0.1, 0.1, 0.0], "direction": "cw"}],
     "2 counter-clockwise and 2 clockwise"),
    ([{"position_m": [0.1, 0.1, 0.0], "direction": "ccw"}, {"position_m": [-0.1, -0.12, 0.0], "direction": "ccw"},
      {"position_m": [0.1, -0.1, 0.0], "direction": "cw"}, {"position_m": [-0.1, 0.1, 0.0], "direction": "cw"}],
     "not opposite"),
    ([{"position_m": [0.1, 0.0, 0.0], "direction": "ccw"}, {"position_m": [-0.1, 0.0, 0.0], "direction": "ccw"},
      {"position_m": [0.2, 0.0, 0.0], "direction": "cw"}, {"position_m": [-0.2, 0.0, 0.0], "direction": "cw"}],
     "one line"),
    ([{"position_m": [0.1, 0.1, 0.0], "direction": "left"}] * 4, "not one of ccw, cw"),
    ([{"position_m": [9.0, 0.1, 0.0], "direction": "ccw"}] * 4, "above the maximum"),
    ([{"position_m": [0.1, 0.1], "direction": "ccw"}] * 4, "expected 3 values"),
])
def test_a_layout_the_allocator_cannot_fly_is_refused_with_the_reason(rotors, reason):
    with pytest.raises(ConfigError, match=reason):
        _with_rotors(rotors)


def test_the_flip_s_default_size_follows_the_airframe():
    """The paper's 26 rad/s and 0.2 s ramps where they fit (the paper vehicle, the racer); on a PX4 SIH-like
    airframe (1 kg, J 0.025, 5 N rotors at 0.17 m per axis: ~68 rad/s^2) a gentler flip that the flip check
    accepts with margin."""
    assert flip_size(PX4) == (26.0, 0.2)
    assert flip_size(RACER) == (26.0, 0.2)
    sih = dataclasses.replace(PX4, mass_kg=1.0, inertia_kg_m2=(0.025, 0.025, 0.030), arm_length_m=0.17 * math.sqrt(2),
                              thrust_coef_n_s2=5e-6, torque_coef_m=0.02, motor_time_constant_s=0.05)
    alpha = sih.torque_bounds_nm()[0] / 0.025
    assert alpha == pytest.approx(68.0, rel=1e-9)
    w, ramp = flip_size(sih)
    assert w / ramp == pytest.approx(0.6 * alpha, rel=1e-9)  # under the check's 70 %
    assert w * ramp == pytest.approx(math.pi, rel=1e-9)  # the two ramps turn it half a turn
    assert 10.0 < w < 12.0


def test_the_double_flip_flies_alike_in_either_motor_order():
    """Offline, idealised vehicle, plant and controller both given the file: only the numbering differs."""
    scn = load_scenario(SCENARIOS / "paper_double_flip.yaml")
    results = [run_offline(dataclasses.replace(scn, vehicle=v, model=v), "adrc", seed=1, record=False).metrics
               for v in (PX4, BETAFLIGHT)]
    a, b = results
    assert abs(a.rotation_deg - 720.0) < 10.0
    assert b.rotation_deg == pytest.approx(a.rotation_deg, abs=0.5)
    assert b.rms_rate_error_rad_s == pytest.approx(a.rms_rate_error_rad_s, rel=0.02)
    assert b.altitude_lost_m == pytest.approx(a.altitude_lost_m, abs=0.05)
