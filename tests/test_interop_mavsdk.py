"""MAVSDK-Python, unmodified, against the daemon and its SITL: discovery, telemetry, actions, offboard, params.

MAVSDK connects as a user's script does (``udpin://0.0.0.0:<api port>``) and is judged by
what its own plugins report. The SITL runs in lockstep at ``--speed 1``: MAVSDK streams
offboard setpoints at 20 Hz of wall time, so simulated time must pace wall time.
"""

from __future__ import annotations

import asyncio
import math
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mavsdk.asyncio import Autopilot, Vehicle
from mavsdk.asyncio.plugins.offboard import AttitudeRate
from mavsdk.asyncio.plugins.param import ParamError
from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState

from autopilot.params.defs import PARAM_DEFS
from autopilot.params.vehicle_file import load_vehicle
from sitl.eval.flight_report import load_csv
from sitl.plant.battery import Pack

import interop_helpers as ih

OFFBOARD_LOSS_S = 5.0  # COM_OF_LOSS_T for the flight: an order above any stall of a busy test machine
TAKEOFF_ALT_M = 8.0  # high enough that a quarter roll (thrust sideways for a moment) stays clear of the ground
ROLL_RATE_DEG_S = 90.0
ROLL_TIME_S = 1.0
ROLL_TOLERANCE_DEG = 5.0  # true roll against 90 deg/s x the time the setpoint was in force (0.3 deg measured)
SETTLE_S = 0.3  # of vehicle time after the roll setpoint ends, before the angle is read
TELEMETRY_TOLERANCE_DEG = 2.0  # MAVSDK's roll (the estimate) against the true one at its vehicle time (0.5 measured)
STEP_S = 0.002  # one flight-record row per 500 Hz control step
LEVEL_DEG = 5.0
OFFBOARD_HOVER_S = 4.0
OFFBOARD_MODE = (6, 0)  # PX4 (main, sub) modes
LAND_MODE = (4, 6)


def roll_rad(truth: dict[str, np.ndarray]) -> np.ndarray:
    """Euler roll of the true attitude (ZYX), unwrapped."""
    qw, qx, qy, qz = truth["qw"], truth["qx"], truth["qy"], truth["qz"]
    return np.unwrap(np.arctan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy)))


def f32(x: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


@pytest.fixture(scope="module")
def ground(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ih.SimVehicle]:
    """One vehicle on the ground for the tests that leave it there, disarmed, as they found it."""
    v = ih.start_vehicle(tmp_path_factory.mktemp("mavsdk_ground"), speed=1.0)
    try:
        yield v
    finally:
        v.close()


def test_mavsdk_discovers_a_px4_quadrotor_and_reads_its_ground_telemetry(ground: ih.SimVehicle) -> None:
    async def scenario() -> None:
        async with ih.mavsdk_drone(ground.api_port) as d:
            tel = d.telemetry
            assert await d.system.is_connected()
            assert await d.system.autopilot_type() == Autopilot.PX4
            assert await d.system.vehicle_type() == Vehicle.MULTICOPTER
            assert 1 in await d.system.component_ids()
            await ih.first(tel.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, "ON_GROUND")
            assert await tel.armed() is False
            assert await tel.in_air() is False
            assert await tel.flight_mode() == FlightMode.HOLD  # AUTO.LOITER on the wire
            q = await ih.first(tel.subscribe_attitude_quaternion(), lambda q: math.isfinite(q.w), "an attitude")
            assert math.isclose(math.hypot(q.w, q.x, q.y, q.z), 1.0, abs_tol=1e-3)
            assert abs(q.w) > 0.999, q  # level on the ground, facing north
            w = await ih.first(tel.subscribe_attitude_angular_velocity_body(),
                               lambda w: math.isfinite(w.roll_rad_s), "a body rate")
            assert max(abs(w.roll_rad_s), abs(w.pitch_rad_s), abs(w.yaw_rad_s)) < 0.05, w
            # Honest health: IMU and arming checks fine, no GPS so no global position.
            health = await ih.first(tel.subscribe_health(), lambda h: h.is_armable, "is_armable")
            assert health.is_gyrometer_calibration_ok and health.is_accelerometer_calibration_ok
            assert not health.is_global_position_ok
    asyncio.run(scenario())


def test_mavsdk_reads_the_plants_battery_through_its_telemetry_plugin(ground: ih.SimVehicle) -> None:
    """On the ground, motors off: the realistic vehicle's pack at rest, its open-circuit voltage at the starting
    charge (sitl/plant/battery.py), as the SITL's BATTERY_STATUS gave it to the daemon."""
    spec = load_vehicle(ih.harness.REPO / "config" / "vehicle.yaml").battery  # the SITL's default vehicle
    pack = Pack(spec)

    async def scenario() -> None:
        async with ih.mavsdk_drone(ground.api_port) as d:
            # Until its first BATTERY_STATUS MAVSDK shows SYS_STATUS's voltage_battery, whose "unknown"
            # (UINT16_MAX mV, before the plant's first report) it reads as 65.5 V: wait past that.
            b = await ih.first(d.telemetry.subscribe_battery(), lambda b: 0.0 < b.voltage_v < 60.0,
                               "a battery voltage")
            assert b.voltage_v == pytest.approx(pack.open_circuit_v(spec.charge_start), abs=0.01)
            assert b.remaining_percent == pytest.approx(100.0 * spec.charge_start, abs=1.0)
    asyncio.run(scenario())


def test_mavsdk_reads_and_writes_parameters_with_their_px4_types(ground: ih.SimVehicle) -> None:
    defaults = {d.name: d for d in PARAM_DEFS}

    async def scenario() -> None:
        async with ih.mavsdk_drone(ground.api_port) as d:
            p = d.param
            assert await p.get_param_float("MC_ROLL_P") == f32(defaults["MC_ROLL_P"].default)
            assert await p.get_param_int("ATT_CTRL") == defaults["ATT_CTRL"].default  # INT32, bytewise
            # A value float32 cannot hold exactly: the echo must be the stored float32 or MAVSDK fails.
            await p.set_param_float("COM_OBL_HOLD_T", 4.1)
            assert await p.get_param_float("COM_OBL_HOLD_T") == f32(4.1)
            await p.set_param_float("COM_OBL_HOLD_T", defaults["COM_OBL_HOLD_T"].default)
            await p.set_param_int("ADRC_ESO_ORDER", 2)
            assert await p.get_param_int("ADRC_ESO_ORDER") == 2
            await p.set_param_int("ADRC_ESO_ORDER", defaults["ADRC_ESO_ORDER"].default)
            with pytest.raises(ParamError):
                await p.set_param_float("ADRC_LAMBDA", 1e9)  # out of range: refused, value unchanged
            assert await p.get_param_float("ADRC_LAMBDA") == f32(defaults["ADRC_LAMBDA"].default)
            with pytest.raises(ParamError):
                await p.get_param_float("NO_SUCH_PARAM")
            every = await p.get_all_params()
            floats = {q.name: q.value for q in every.float_params}
            ints = {q.name: q.value for q in every.int_params}
            assert set(floats) == {d.name for d in PARAM_DEFS if d.kind == "float"}
            assert set(ints) == {d.name for d in PARAM_DEFS if d.kind == "int"}
            assert ints["MOT_LEAD_EN"] == defaults["MOT_LEAD_EN"].default
            assert floats["MC_ROLL_P"] == f32(defaults["MC_ROLL_P"].default)
    asyncio.run(scenario())


def test_mavsdk_flies_takeoff_offboard_quarter_roll_hold_and_land(tmp_path: Path) -> None:
    """arm/disarm, takeoff to set_takeoff_altitude, 90 deg/s of roll for 1 s of the vehicle's time through
    offboard ends at 90 deg (true, and as MAVSDK reports it), offboard.stop levels and holds altitude, land
    disarms."""
    v = ih.start_vehicle(tmp_path, speed=1.0)
    after_roll: list[Any] = []  # MAVSDK's attitude SETTLE_S after the roll

    async def scenario() -> None:
        async with ih.mavsdk_drone(v.api_port) as d:
            tel, act, off, par = d.telemetry, d.action, d.offboard, d.param
            await ih.first(tel.subscribe_health(), lambda h: h.is_armable, "is_armable")
            await act.arm()
            assert await tel.armed(), "the heartbeat did not say armed right after the ACK"
            await act.disarm()
            assert not await tel.armed()

            await par.set_param_float("MPC_TKO_SPEED", 3.0)  # quicker test flight
            await par.set_param_float("MPC_LAND_SPEED", 1.5)
            # MAVSDK streams setpoints from its own threads by the wall clock: on a loaded machine this
            # process can stall past the default 0.5 s, and the offboard-loss failsafe (tested elsewhere)
            # would end the flight. A pilot on a busy link raises COM_OF_LOSS_T the same way.
            await par.set_param_float("COM_OF_LOSS_T", OFFBOARD_LOSS_S)
            hover = await par.get_param_float("MPC_THR_HOVER")
            await act.arm()
            # Takeoff (NaN altitude) within a millisecond of the PARAM_SET's echo: the daemon must use
            # the new MIS_TAKEOFF_ALT even though it is applied only at the next control step.
            await act.set_takeoff_altitude(TAKEOFF_ALT_M)
            await act.takeoff()
            assert await tel.flight_mode() == FlightMode.TAKEOFF
            assert await par.get_param_float("MIS_TAKEOFF_ALT") == TAKEOFF_ALT_M  # what it writes on PX4
            await ih.first(tel.subscribe_in_air(), bool, "in_air")
            await ih.first(tel.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, "HOLD after takeoff")
            pos = await ih.first(tel.subscribe_position_velocity_ned(), lambda p: True, "a local position")
            assert abs(-pos.position.down_m - TAKEOFF_ALT_M) < 0.5, pos.position.down_m

            await off.set_attitude_rate(AttitudeRate(0.0, 0.0, 0.0, hover))
            await off.start()  # right after the first setpoint, as MAVSDK's examples do
            assert await tel.flight_mode() == FlightMode.OFFBOARD
            # MAVSDK stops streaming 3 s after start() unless heartbeats say OFFBOARD: hover past that.
            await asyncio.sleep(OFFBOARD_HOVER_S)
            assert await tel.flight_mode() == FlightMode.OFFBOARD, "setpoints stopped: offboard-loss failsafe"
            # Timed by the vehicle's clock (ATTITUDE time_boot_ms: simulated time), not by a wall-clock sleep: the
            # plant at --speed 1 gets less than real time on a busy machine. How long the roll setpoint was in
            # force and what it did are judged afterwards from the flight record and the truth log.
            await off.set_attitude_rate(AttitudeRate(ROLL_RATE_DEG_S, 0.0, 0.0, hover))
            t_us = (await tel.attitude_euler()).timestamp_us
            await ih.first(tel.subscribe_attitude_euler(), lambda e: e.timestamp_us >= t_us + ROLL_TIME_S * 1e6,
                           "the vehicle's clock 1 s on")
            await off.set_attitude_rate(AttitudeRate(0.0, 0.0, 0.0, hover))
            t_us = (await tel.attitude_euler()).timestamp_us
            after_roll.append(await ih.first(tel.subscribe_attitude_euler(),
                                             lambda e: e.timestamp_us >= t_us + SETTLE_S * 1e6, "the roll settled"))
            w = await tel.attitude_angular_velocity_body()
            assert await tel.flight_mode() == FlightMode.OFFBOARD, "MAVSDK stopped streaming setpoints"
            assert abs(w.roll_rad_s) < 0.5, w

            await off.stop()  # DO_SET_MODE AUTO.LOITER: level, hold the altitude it has
            assert await tel.flight_mode() == FlightMode.HOLD
            await ih.first(tel.subscribe_attitude_euler(),
                           lambda e: abs(e.roll_deg) < LEVEL_DEG and abs(e.pitch_deg) < LEVEL_DEG, "level")
            assert await tel.in_air()

            await act.land()
            await ih.first(tel.subscribe_armed(), lambda a: not a, "disarmed after landing", timeout_s=40)
            await ih.first(tel.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, "ON_GROUND")
            await act.disarm()  # already disarmed by the landing: still a success
    try:
        asyncio.run(scenario())
    finally:
        codes = v.close()
    assert codes == {"daemon": 0, "sitl": 0}, codes
    # From the switch to OFFBOARD to the landing command, the true altitude never came near the ground.
    truth, record = load_csv(v.truth_log), load_csv(v.log_dir / "flight_record.csv")
    # The record's mode column is custom_mode printed with 7 significant digits (AUTO.LAND's
    # 100925440 reads 100925400), so decode (main, sub) by rounding rather than compare it exactly.
    modes = np.round(record["mode"] / 65536.0).astype(np.int64)
    main, sub = modes % 256, modes // 256
    t_offboard = record["t_s"][np.argmax((main == OFFBOARD_MODE[0]) & (sub == OFFBOARD_MODE[1]))]
    after = (record["t_s"] > t_offboard) & (main == LAND_MODE[0]) & (sub == LAND_MODE[1])
    t_land = record["t_s"][np.argmax(after)]
    window = (truth["t"] >= t_offboard) & (truth["t"] <= t_land)
    assert t_land > t_offboard and window.any()
    assert np.min(-truth["z"][window]) > 1.0, "the quarter roll came close to the ground"
    # The roll: 90 deg/s for as long as the vehicle had that setpoint, in its own time.
    rolling = (main == OFFBOARD_MODE[0]) & (np.abs(record["wdx"] - math.radians(ROLL_RATE_DEG_S)) < 1e-3)
    rolled_s = float(np.count_nonzero(rolling)) * STEP_S
    assert 0.8 * ROLL_TIME_S < rolled_s < 1.6 * ROLL_TIME_S, rolled_s
    (rolled,) = after_roll
    t_read = rolled.timestamp_us * 1e-6  # when the vehicle sent the attitude MAVSDK reported after the roll
    true_roll_deg = math.degrees(float(np.interp(t_read, truth["t"], roll_rad(truth))))
    assert abs(true_roll_deg - ROLL_RATE_DEG_S * rolled_s) < ROLL_TOLERANCE_DEG, (true_roll_deg, rolled_s)
    assert abs(rolled.roll_deg - true_roll_deg) < TELEMETRY_TOLERANCE_DEG, (rolled.roll_deg, true_roll_deg)
    assert truth["armed"][-1] == 0 and truth["on_ground"][-1] == 1
