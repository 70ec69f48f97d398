"""What the plant's sensors tell beyond the IMU, as PX4 streams it: VIBRATION, ESC_STATUS / ESC_INFO, the battery.

- VIBRATION: PX4's metrics from the IMU samples (src/modules/sensors/vehicle_imu, VehicleIMU.cpp), each a
  first-order filter 0.99 m + 0.01 x over every sample of
      accel  |a_k - a_(k-1)|    (m/s^2)         -> vibration_z
      gyro   |w_k - w_(k-1)|    (rad/s)         -> vibration_y
      coning |w_k x w_(k-1)|    (rad^2/s^2)     -> vibration_x
  as PX4's VIBRATION stream maps them; clipping counts 0 (the plant's IMU saturates without counting).
- ESC_STATUS / ESC_INFO: the rotor rpm the plant's ESCs report (its ESC_STATUS before each HIL_SENSOR),
  forwarded only while such reports arrive; voltage and current as the plant gave them (0 for DShot rpm
  telemetry, which carries neither).
- BATTERY_STATUS and SYS_STATUS's battery fields: the plant's pack as its BATTERY_STATUS reports it (only a
  plant that models one sends it), validated here; without one, SYS_STATUS says "unknown".

Pure bookkeeping and message building: no sockets, no clocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.esc_messages import EscInfoMessage, EscStatusMessage, esc_info, esc_status

M = mavlink
UINT16_MAX = 0xFFFF
CELLS_MAX = 10  # BATTERY_STATUS.voltages[]; more cells go to voltages_ext, which no pack here needs
VOLTAGE_MAX_V = 100.0  # past any multirotor pack: a larger report is not a battery
CURRENT_MAX_A = 1000.0
ESC_STALE_US = 500_000  # rotor reports older than this (sensor time) are not forwarded


@dataclass(frozen=True, slots=True)
class BatteryReport:
    time_usec: int
    voltage_v: float  # terminal voltage of the pack
    current_a: float  # pack current (discharge positive)
    discharged_mah: float
    remaining: float  # state of charge [0, 1]
    cells: int


def battery_from_plant(m: Any, time_usec: int) -> BatteryReport | None:
    """The plant's BATTERY_STATUS, or None when it is not a believable pack (every outside input validated)."""
    try:
        cells_mv = [int(v) for v in m.voltages[:CELLS_MAX] if int(v) != UINT16_MAX]
        current_a = float(m.current_battery) / 100.0
        consumed = float(m.current_consumed)
        remaining = float(m.battery_remaining)
    except (AttributeError, TypeError, ValueError):
        return None
    voltage = sum(cells_mv) / 1000.0
    if not cells_mv or not 0.0 < voltage < VOLTAGE_MAX_V or not math.isfinite(current_a) \
            or abs(current_a) > CURRENT_MAX_A or not 0.0 <= remaining <= 100.0:
        return None
    return BatteryReport(time_usec, voltage, current_a, max(0.0, consumed), remaining / 100.0, len(cells_mv))


class VibrationMetric:
    """PX4's three vibration metrics over the raw IMU samples."""

    __slots__ = ("accel", "gyro", "coning", "_a", "_w")

    def __init__(self) -> None:
        self.accel = self.gyro = self.coning = 0.0
        self._a: tuple[float, float, float] | None = None
        self._w: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def update(self, gyro: tuple[float, float, float], accel: tuple[float, float, float]) -> None:
        a0 = self._a
        w0 = self._w
        self._a, self._w = accel, gyro
        if a0 is None:  # the first sample has no predecessor
            return
        dax, day, daz = accel[0] - a0[0], accel[1] - a0[1], accel[2] - a0[2]
        dwx, dwy, dwz = gyro[0] - w0[0], gyro[1] - w0[1], gyro[2] - w0[2]
        cx = gyro[1] * w0[2] - gyro[2] * w0[1]
        cy = gyro[2] * w0[0] - gyro[0] * w0[2]
        cz = gyro[0] * w0[1] - gyro[1] * w0[0]
        acc = math.sqrt(dax * dax + day * day + daz * daz)
        gyr = math.sqrt(dwx * dwx + dwy * dwy + dwz * dwz)
        con = math.sqrt(cx * cx + cy * cy + cz * cz)
        if math.isfinite(acc + gyr + con):  # a non-finite sample must not poison the filters for good
            self.accel = 0.99 * self.accel + 0.01 * acc
            self.gyro = 0.99 * self.gyro + 0.01 * gyr
            self.coning = 0.99 * self.coning + 0.01 * con


class SensorTelemetry:
    """The latest of each, kept by the daemon's step hook and sim link; read by TelemetryBuilder."""

    def __init__(self) -> None:
        self.vibration = VibrationMetric()
        self.battery: BatteryReport | None = None
        self.time_usec = 0  # sensor time of the last IMU sample
        self._esc: tuple[int, tuple[int, int, int, int]] | None = None  # (time_usec, rpm)
        self._esc_reports = 0  # ESC_INFO.counter: rotor reports received from the plant

    def on_sample(self, time_usec: int, gyro: tuple[float, float, float], accel: tuple[float, float, float],
                  rotors_rad_s: tuple[float, float, float, float] | None) -> None:
        self.time_usec = time_usec
        self.vibration.update(gyro, accel)
        if rotors_rad_s is not None:
            k = 60.0 / (2.0 * math.pi)
            r = rotors_rad_s
            self._esc = (time_usec, (round(r[0] * k), round(r[1] * k), round(r[2] * k), round(r[3] * k)))
            self._esc_reports += 1

    def _esc_fresh(self) -> tuple[int, tuple[int, int, int, int]] | None:
        e = self._esc
        return e if e is not None and self.time_usec - e[0] <= ESC_STALE_US else None

    # -- messages ---------------------------------------------------------------------------------------------
    def vibration_message(self) -> mavlink.MAVLink_vibration_message | None:
        if self.time_usec == 0:
            return None  # no IMU sample yet
        v = self.vibration
        return M.MAVLink_vibration_message(self.time_usec, v.coning, v.gyro, v.accel, 0, 0, 0)

    def esc_status_message(self) -> EscStatusMessage | None:
        e = self._esc_fresh()
        return None if e is None else esc_status(e[0], e[1], (0.0,) * 4, (0.0,) * 4)

    def esc_info_message(self) -> EscInfoMessage | None:
        e = self._esc_fresh()
        if e is None:
            return None
        return esc_info(e[0], self._esc_reports, 0b1111)

    def battery_message(self) -> mavlink.MAVLink_battery_status_message | None:
        b = self.battery
        if b is None:
            return None
        per_cell = int(round(b.voltage_v * 1000.0 / b.cells))
        volts = [min(per_cell, UINT16_MAX - 1)] * b.cells + [UINT16_MAX] * (CELLS_MAX - b.cells)
        return M.MAVLink_battery_status_message(
            0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 32767, volts,
            int(round(b.current_a * 100.0)), int(round(b.discharged_mah)), -1, int(round(b.remaining * 100.0)))

    def sys_status_battery(self) -> tuple[int, int, int]:
        """SYS_STATUS voltage_battery (mV), current_battery (cA), battery_remaining (%): unknown without a pack."""
        b = self.battery
        if b is None:
            return UINT16_MAX, -1, -1
        return (min(int(round(b.voltage_v * 1000.0)), UINT16_MAX - 1), int(round(b.current_a * 100.0)),
                int(round(b.remaining * 100.0)))
