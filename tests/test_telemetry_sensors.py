"""VIBRATION, ESC_STATUS / ESC_INFO and the battery, as PX4 streams them, read with pymavlink.

Unit tests check each piece on its own (PX4's vibration filters on known samples, the ESC messages'
CRC_EXTRA recomputed from their definitions, the plant's battery report validated). The flight tests run
the stack: on the realistic vehicle (rotor rpm telemetry, a 4S pack) the ground station gets all of them,
with VIBRATION equal to PX4's metric recomputed here from the very IMU samples the daemon logged (sim.tlog)
and the ESC rpm near the true rotor speeds; on the idealised vehicle (neither) none of them, and SYS_STATUS
says the battery is unknown.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from pymavlink.dialects.v20 import common
from pymavlink.generator import mavcrc

from autopilot.mavlink.esc_messages import ESC_CONNECTION_TYPE_DSHOT, EscInfoMessage, EscStatusMessage
from autopilot.mavlink.sensor_telemetry import UINT16_MAX, VibrationMetric, battery_from_plant

import harness

M = common  # the dialect the test ground station (sitl/gcs_client.py) speaks
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
RPM_TOLERANCE = 300.0  # the report is 2 ms old and 10 rpm noisy; hover is ~6000 rpm
MESSAGES_WITHOUT = 400  # telemetry messages read to show one kind never comes (ESC_STATUS would be ~1 in 20)


def crc_extra(name: str, wire_fields: list[tuple[str, str, int]]) -> int:
    """MAVLink's CRC_EXTRA of a message from its definition (pymavlink's generator, mavparse.message_checksum)."""
    crc = mavcrc.x25crc()
    crc.accumulate_str(name + " ")
    for ftype, fname, n in wire_fields:
        crc.accumulate_str(ftype + " ")
        crc.accumulate_str(fname + " ")
        if n:
            crc.accumulate([n])
    return (crc.crc & 0xFF) ^ (crc.crc >> 8)


@pytest.mark.parametrize("cls", [EscStatusMessage, EscInfoMessage])
def test_the_esc_messages_crc_extra_follows_from_their_definitions(cls: type) -> None:
    # fieldtypes in declared order, array_lengths in wire order (as pymavlink's generated classes)
    fields = [(cls.fieldtypes[cls.fieldnames.index(n)], n, cls.array_lengths[i])
              for i, n in enumerate(cls.ordered_fieldnames)]
    assert crc_extra(cls.msgname, fields) == cls.crc_extra


def test_pymavlink_decodes_the_esc_messages_once_it_knows_them(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(common.mavlink_map, EscStatusMessage.id, EscStatusMessage)
    monkeypatch.setitem(common.mavlink_map, EscInfoMessage.id, EscInfoMessage)
    mav = M.MAVLink(None, 1, 1)
    frames = (EscStatusMessage(0, 123, [1, 2, 3, 4], [0.5] * 4, [1.5] * 4).pack(mav)
              + EscInfoMessage(0, 456, 7, 4, ESC_CONNECTION_TYPE_DSHOT, 15, [0] * 4, [0] * 4, [32767] * 4).pack(mav))
    status, info = M.MAVLink(None, 255, 190).parse_buffer(frames)
    assert status.get_type() == "ESC_STATUS" and status.rpm == [1, 2, 3, 4] and status.voltage == [0.5] * 4
    assert info.get_type() == "ESC_INFO" and (info.counter, info.count, info.info) == (7, 4, 15)
    assert info.temperature == [32767] * 4


def test_vibration_follows_px4s_filters_of_sample_differences() -> None:
    v = VibrationMetric()
    a, w = (0.0, 0.0, -9.8), (0.1, 0.0, 0.0)
    for _ in range(100):
        v.update(w, a)
    assert (v.accel, v.gyro, v.coning) == (0.0, 0.0, 0.0)  # constant samples: no vibration
    n = 2000
    for k in range(n):  # accel z alternating +-1 m/s^2 about gravity: |a_k - a_(k-1)| = 2 every sample
        v.update((0.1, 0.0, 0.0) if k % 2 else (0.0, 0.1, 0.0), (0.0, 0.0, -9.8 + (1.0 if k % 2 else -1.0)))
    assert v.accel == pytest.approx(2.0 * (1.0 - 0.99**n), rel=1e-9)
    assert v.gyro == pytest.approx(math.sqrt(2) * 0.1 * (1.0 - 0.99**n), rel=1e-9)
    assert v.coning == pytest.approx(0.01 * (1.0 - 0.99**n), rel=1e-9)  # |w_k x w_(k-1)| = 0.1 * 0.1
    v.update((math.nan, 0.0, 0.0), (0.0, 0.0, -9.8))
    assert math.isfinite(v.accel + v.gyro + v.coning)


def battery_msg(**kw: object) -> SimpleNamespace:
    base: dict[str, object] = dict(voltages=[4000] * 4 + [UINT16_MAX] * 6, current_battery=1234, current_consumed=50,
                                   battery_remaining=80)
    base.update(kw)
    return SimpleNamespace(**base)


def test_the_plants_battery_report_is_taken_only_when_believable() -> None:
    b = battery_from_plant(battery_msg(), 7)
    assert b is not None and (b.voltage_v, b.current_a, b.discharged_mah, b.remaining, b.cells) == (
        16.0, 12.34, 50.0, 0.8, 4)
    for bad in (dict(voltages=[UINT16_MAX] * 10), dict(battery_remaining=150), dict(current_battery=math.nan),
                dict(voltages="x"), dict(voltages=[60000] * 10)):
        assert battery_from_plant(battery_msg(**bad), 7) is None, bad


def fly_and_listen(tmp: Path, vehicle: str | None, n: int) -> tuple[list, harness.Stack]:
    """Arm and take off to 3 m, then the next ``n`` messages on the GCS link."""
    extra = ["--vehicle", str(harness.REPO / vehicle)] if vehicle else None
    with harness.stack(tmp, sitl_extra=extra, daemon_extra=None) as s:
        g = s.gcs
        g.wait_vehicle()
        assert g.arm().result == M.MAV_RESULT_ACCEPTED
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0).result == M.MAV_RESULT_ACCEPTED
        g.recv("STATUSTEXT", timeout_s=60, cond=lambda m: "takeoff done" in m.text)
        msgs = [g.recv() for _ in range(n)]
        assert s.close() == {"daemon": 0, "sitl": 0}
    return msgs, s


def px4_vibration_from_tlog(tlog: Path, until_usec: int) -> tuple[float, float, float]:
    """PX4's metrics over the HIL_SENSOR samples the daemon stepped (each time_usec once) up to ``until_usec``."""
    v = VibrationMetric()
    seen: set[int] = set()
    for m in harness.read_tlog(tlog):
        if m.get_type() == "HIL_SENSOR" and m.time_usec not in seen and m.time_usec <= until_usec:
            seen.add(m.time_usec)
            v.update((m.xgyro, m.ygyro, m.zgyro), (m.xacc, m.yacc, m.zacc))
    return v.coning, v.gyro, v.accel


def test_the_realistic_vehicle_streams_vibration_esc_and_battery(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(common.mavlink_map, EscStatusMessage.id, EscStatusMessage)
    monkeypatch.setitem(common.mavlink_map, EscInfoMessage.id, EscInfoMessage)
    msgs, s = fly_and_listen(tmp_path, None, MESSAGES_WITHOUT)
    by_type: dict[str, list] = {}
    for m in msgs:
        by_type.setdefault(m.get_type(), []).append(m)
    vib = by_type["VIBRATION"][-1]
    expected = px4_vibration_from_tlog(s.log_dir / "sim.tlog", vib.time_usec)
    assert (vib.vibration_x, vib.vibration_y, vib.vibration_z) == pytest.approx(expected, rel=1e-5)
    assert vib.vibration_z > 0.1  # rotor-synchronous vibration in hover (config/vehicle.yaml)
    truth = np.loadtxt(s.truth_log, delimiter=",", skiprows=1)
    header = s.truth_log.read_text().split("\n", 1)[0].split(",")
    rotors = [header.index(f"o{i}") for i in range(1, 5)]
    for esc in by_type["ESC_STATUS"]:
        row = int(np.argmin(np.abs(truth[:, 0] * 1e6 - esc.time_usec)))
        assert esc.rpm == pytest.approx(list(truth[row, rotors] * RPM_PER_RAD_S), abs=RPM_TOLERANCE)
    info = by_type["ESC_INFO"][-1]
    assert (info.count, info.connection_type, info.info) == (4, ESC_CONNECTION_TYPE_DSHOT, 0b1111)
    bat = by_type["BATTERY_STATUS"][-1]
    cells = [v for v in bat.voltages if v != UINT16_MAX]
    assert len(cells) == 4 and 3500 < cells[0] < 4200 and bat.current_battery > 100  # hovering draws amps
    sys = by_type["SYS_STATUS"][-1]
    assert 14000 < sys.voltage_battery < 16800 and sys.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_BATTERY


def test_the_idealised_vehicle_has_no_rotor_telemetry_or_battery_to_report(tmp_path: Path) -> None:
    msgs, _ = fly_and_listen(tmp_path, "config/vehicle_ideal.yaml", MESSAGES_WITHOUT)
    kinds = {m.get_type() for m in msgs}
    assert "VIBRATION" in kinds and not kinds & {"UNKNOWN_290", "UNKNOWN_291", "BATTERY_STATUS"}
    sys = [m for m in msgs if m.get_type() == "SYS_STATUS"][-1]
    assert (sys.voltage_battery, sys.current_battery, sys.battery_remaining) == (UINT16_MAX, -1, -1)
