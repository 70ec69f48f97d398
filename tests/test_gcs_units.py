"""The ground station's pure parts: flag parsing, parameter wire encoding, the flip's rotation estimate."""

from __future__ import annotations

import math
import struct
from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.core.frames import q_from_axis_angle, q_mul
from autopilot.gcs import params
from autopilot.gcs.cli import parse_args
from autopilot.gcs.errors import BadValue
from autopilot.gcs.flip import FlipMonitor, FlipRequest
from autopilot.gcs.vehicle import set_mode_params
from autopilot.identity.px4_modes import FlightMode, MainMode

M = mavlink


def _param(kind: int, value: float | int = 0) -> params.Param:
    return params.Param("X", value, kind, 0, 1)


def _attitude(q: tuple[float, float, float, float]) -> SimpleNamespace:
    return SimpleNamespace(get_type=lambda: "ATTITUDE_QUATERNION", q1=q[0], q2=q[1], q3=q[2], q4=q[3])


def test_common_flags_work_before_and_after_the_subcommand() -> None:
    before, _ = parse_args(["--port", "14600", "--timeout", "3", "status"])
    after, _ = parse_args(["status", "--port", "14600", "--timeout", "3"])
    default, _ = parse_args(["param", "get", "mpc_thr_hover"])
    assert (before.port, before.timeout) == (after.port, after.timeout) == (14600, 3.0)
    assert (default.port, default.timeout, default.sysid, default.name) == (14550, 10.0, 1, "MPC_THR_HOVER")


def test_posctl_is_sent_as_posctl_and_other_modes_as_their_px4_encoding() -> None:
    flag = float(M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
    assert set_mode_params("POSCTL", FlightMode.ALTCTL) == (flag, float(MainMode.POSCTL), 0.0)
    assert set_mode_params("AUTO.LOITER", FlightMode.LOITER) == (flag, 4.0, 3.0)


def test_float_values_are_sent_and_expected_as_float32() -> None:
    wire, expected = params.wire_value(_param(M.MAV_PARAM_TYPE_REAL32), "0.1")
    assert wire == expected == struct.unpack("<f", struct.pack("<f", 0.1))[0]
    assert params.same(_param(M.MAV_PARAM_TYPE_REAL32, expected), 0.1000000001)


def test_int_values_travel_bytewise_and_fractions_are_refused() -> None:
    wire, expected = params.wire_value(_param(M.MAV_PARAM_TYPE_INT32), "1")
    assert expected == 1 and struct.pack("<f", wire) == struct.pack("<i", 1)
    msg = SimpleNamespace(param_id="X", param_value=wire, param_type=M.MAV_PARAM_TYPE_INT32, param_index=0,
                          param_count=1)
    assert params.decode(msg).value == 1
    with pytest.raises(BadValue, match="must be an integer"):
        params.wire_value(_param(M.MAV_PARAM_TYPE_INT32), "0.5")


@pytest.mark.parametrize("axis, turns, step_rad", [(1, 2.0, 0.5), (0, -1.0, 2.5), (1, 3.0, 0.05)])
def test_flip_monitor_sums_body_axis_rotation_across_turns(axis: int, turns: float, step_rad: float) -> None:
    monitor = FlipMonitor(axis, start_altitude_m=5.0)
    body_axis = tuple(1.0 if i == axis else 0.0 for i in range(3))
    total = 2.0 * math.pi * turns
    steps = math.ceil(abs(total) / step_rad)
    q = q_from_axis_angle((0.0, 0.0, 1.0), 0.7)  # any heading
    monitor(_attitude(q))
    for _ in range(steps):
        q = q_mul(q, q_from_axis_angle(body_axis, total / steps))  # body-frame increment
        monitor(_attitude(q))
    monitor(SimpleNamespace(get_type=lambda: "LOCAL_POSITION_NED", z=-4.2))
    r = monitor.result()
    assert r.rotation_deg == pytest.approx(360.0 * turns, abs=1e-6)
    assert r.altitude_loss_m == pytest.approx(0.8) and r.samples == steps + 1


def test_flip_request_defaults_are_flipspecs_and_bad_combinations_raise() -> None:
    spec = FlipRequest(axis=1, turns=2.0).spec()
    assert (spec.rate_max_rad_s, spec.ramp_up_s, spec.elevation_s, spec.thrust_elevation) == (26.0, 0.2, 0.5, 1.8)
    with pytest.raises(ValueError, match="shorter than the ramps"):
        FlipRequest(axis=0, turns=0.2, rate_max_rad_s=50.0).spec()


def test_flip_monitor_measures_altitude_lost_from_the_rotation_start_to_1_s_after_it_ends() -> None:
    """As sitl/eval/metrics.py does: the climb of ELEVATION does not hide the loss (the old monitor read
    0 m here), and a dip after T4 + 1 s (the hover that follows) is not the flip's."""
    monitor = FlipMonitor(1, start_altitude_m=5.0)

    def pos(t_ms: int, alt: float) -> SimpleNamespace:
        return SimpleNamespace(get_type=lambda: "LOCAL_POSITION_NED", z=-alt, time_boot_ms=t_ms)

    def text(s: str) -> SimpleNamespace:
        return SimpleNamespace(get_type=lambda: "STATUSTEXT", text=s)

    for msg in (text("FLIP: start +2 turn(s) axis p"), pos(1000, 5.0), text("FLIP: ELEVATION"), pos(1400, 5.6),
                text("FLIP: INCREASE"), pos(1600, 5.4), pos(1900, 5.1), text("FLIP: HOVER"), pos(2200, 5.2),
                pos(2800, 5.05), text("FLIP: complete, level"), pos(2900, 5.3), pos(3000, 4.0)):
        monitor(msg)
    assert monitor.result().altitude_loss_m == pytest.approx(5.6 - 5.05)
