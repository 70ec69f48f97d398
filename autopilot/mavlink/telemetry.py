"""Telemetry: the messages a PX4-like autopilot streams, and a per-link schedule of them.

Message contents come from the commander and its core (estimate, reference,
ESO, motor outputs); rates are per link and adjustable with
SET_MESSAGE_INTERVAL. Scheduling runs on wall time: a GCS wants 50 Hz of
wall clock whatever the simulation speed.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.commander import Commander
from autopilot.core.frames import q_to_euler
from autopilot.mavlink.esc_messages import EscInfoMessage, EscStatusMessage
from autopilot.mavlink.sensor_telemetry import SensorTelemetry

M = mavlink
DEFAULT_RATES_HZ: dict[int, float] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 2.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 20.0,
    M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 50.0,
    M.MAVLINK_MSG_ID_ATTITUDE_TARGET: 20.0,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 20.0,
    M.MAVLINK_MSG_ID_ALTITUDE: 5.0,
    M.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS: 10.0,
    M.MAVLINK_MSG_ID_DEBUG_VECT: 20.0,
    # From the plant's sensors (autopilot/mavlink/sensor_telemetry.py): sent only where the plant gives them.
    M.MAVLINK_MSG_ID_VIBRATION: 1.0,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    EscStatusMessage.id: 5.0,
    EscInfoMessage.id: 1.0,
}
# Messages a SET_MESSAGE_INTERVAL may ask for (streamable from our state).
STREAMABLE = frozenset(DEFAULT_RATES_HZ) | {M.MAVLINK_MSG_ID_HOME_POSITION, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT}
MAX_RATE_HZ = 500.0

SENSORS = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL | M.MAV_SYS_STATUS_SENSOR_3D_MAG
           | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
           | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
           | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)


@dataclass
class Schedule:
    """When each message is next due on one link (wall seconds)."""

    interval_s: dict[int, float] = field(default_factory=lambda: {k: 1.0 / v for k, v in DEFAULT_RATES_HZ.items()})
    next_s: dict[int, float] = field(default_factory=dict)

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL semantics: -1 off, 0 default, else microseconds."""
        if msg_id not in STREAMABLE or not math.isfinite(interval_us):
            return False
        if interval_us == -1:
            self.interval_s.pop(msg_id, None)
        elif interval_us == 0:
            if msg_id in DEFAULT_RATES_HZ:
                self.interval_s[msg_id] = 1.0 / DEFAULT_RATES_HZ[msg_id]
            else:
                self.interval_s.pop(msg_id, None)
        elif interval_us > 0:
            self.interval_s[msg_id] = max(interval_us * 1e-6, 1.0 / MAX_RATE_HZ)
        else:
            return False
        self.next_s.pop(msg_id, None)
        return True

    def due(self, now_s: float) -> list[int]:
        out = []
        for mid, iv in self.interval_s.items():
            nxt = self.next_s.get(mid, now_s)
            if now_s >= nxt:
                out.append(mid)
                # Keep the phase, but never queue a burst after a stall.
                self.next_s[mid] = max(nxt + iv, now_s)
        return out


class TelemetryBuilder:
    """Builds telemetry messages from the commander's state."""

    def __init__(self, commander: Commander, boot_wall_s: float, rejected: Callable[[], tuple[int, int]],
                 sensors: SensorTelemetry | None = None) -> None:
        self.cmd = commander
        self.boot_wall_s = boot_wall_s
        self._rejected = rejected
        self.sensors = sensors if sensors is not None else SensorTelemetry()

    def _ms(self, wall_s: float) -> int:
        # As PX4 in lockstep SITL: the autopilot's clock is the simulation clock, so
        # time_boot_ms is sensor time (wall time only before the first IMU sample).
        t = self.cmd.sensor_time_s
        return int((t if t is not None else wall_s - self.boot_wall_s) * 1000) & 0xFFFFFFFF

    def heartbeat(self) -> mavlink.MAVLink_heartbeat_message:
        c = self.cmd
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (M.MAV_MODE_FLAG_SAFETY_ARMED if c.armed else 0)
        if c.mode.name in ("STABILIZED", "ALTCTL", "ACRO"):
            base |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        base |= M.MAV_MODE_FLAG_STABILIZE_ENABLED
        # BOOT until IMU samples flow and the tilt estimate has aligned on them (ready to arm = STANDBY), as
        # PX4 stays in its init state until the estimator is ready: a GCS that waits for STANDBY can arm.
        status = (M.MAV_STATE_CRITICAL if c.failsafe and c.armed else
                  M.MAV_STATE_ACTIVE if c.armed else
                  M.MAV_STATE_STANDBY if c.sensor_time_s is not None and c.core.estimator.tilt_aligned
                  else M.MAV_STATE_BOOT)
        return M.MAVLink_heartbeat_message(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4, base, c.mode.custom_mode,
                                           status, 3)

    def build(self, msg_id: int, wall_s: float) -> object | None:
        c = self.cmd
        est = c.core.estimator
        out = c.last_output
        t_ms = self._ms(wall_s)
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
            return self.heartbeat()
        if msg_id == M.MAVLINK_MSG_ID_ATTITUDE:
            r, p, y = q_to_euler(est.q)
            w = est.last_gyro_rad_s
            return M.MAVLink_attitude_message(t_ms, r, p, y, w[0], w[1], w[2])
        if msg_id == M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION:
            q = est.q
            w = est.last_gyro_rad_s
            return M.MAVLink_attitude_quaternion_message(t_ms, q[0], q[1], q[2], q[3], w[0], w[1], w[2], [0, 0, 0, 0])
        if msg_id == M.MAVLINK_MSG_ID_ATTITUDE_TARGET:
            ref = c.core.reference
            thrust = out.allocation.thrust_n / c.cfg.limits.thrust_max_n if out is not None else 0.0
            return M.MAVLink_attitude_target_message(t_ms, 0, list(ref.q_d), *ref.rate_d_rad_s, thrust)
        if msg_id == M.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            return M.MAVLink_local_position_ned_message(t_ms, 0.0, 0.0, -c.altitude_m, 0.0, 0.0, est.vz_m_s)
        if msg_id == M.MAVLINK_MSG_ID_ALTITUDE:
            alt = c.altitude_m
            return M.MAVLink_altitude_message(int(wall_s * 1e6), alt, alt, alt, alt, alt, alt)
        if msg_id == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            alt_mm = int(c.altitude_m * 1000)
            yaw = q_to_euler(est.q)[2]
            hdg = int((math.degrees(yaw) % 360.0) * 100)
            return M.MAVLink_global_position_int_message(t_ms, 0, 0, alt_mm, alt_mm, 0, 0,
                                                         int(est.vz_m_s * 100), hdg)
        if msg_id == M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            return M.MAVLink_extended_sys_state_message(M.MAV_VTOL_STATE_UNDEFINED, int(c.landed_state))
        if msg_id == M.MAVLINK_MSG_ID_SYS_STATUS:
            rejected, received = self._rejected()
            drop = int(10000 * rejected / max(1, rejected + received))
            # Gyro/accel healthy only while samples are fresh (what arming checks), so a
            # GCS can wait for "armable" instead of trying (MAVSDK health.is_armable).
            imu_ok = c.imu_fresh(wall_s) and not c.failsafe.startswith("IMU")
            health = SENSORS if imu_ok else SENSORS & ~(
                M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL)
            # PX4's PREARM_CHECK bit: the arming checks pass (MAVSDK's health.is_armable, QGC's "Ready").
            if c.armed or not c.arming_refusal(wall_s):
                health |= M.MAV_SYS_STATUS_PREARM_CHECK
            present = SENSORS | M.MAV_SYS_STATUS_PREARM_CHECK
            if self.sensors.battery is not None:
                present |= M.MAV_SYS_STATUS_SENSOR_BATTERY
                health |= M.MAV_SYS_STATUS_SENSOR_BATTERY
            mv, ca, pct = self.sensors.sys_status_battery()
            return M.MAVLink_sys_status_message(present, present, health, 0, mv, ca, pct, drop,
                                                min(rejected, 65535), 0, 0, 0, 0)
        if msg_id == M.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS:
            m = list(out.motor_cmd) if out is not None else [0.0] * 4
            return M.MAVLink_actuator_output_status_message(int(wall_s * 1e6), 0b1111, m + [0.0] * 28)
        if msg_id == M.MAVLINK_MSG_ID_DEBUG_VECT:
            z = c.core.controller.zeta_hat_nm
            return M.MAVLink_debug_vect_message(b"ZETA_HAT", int(wall_s * 1e6), z[0], z[1], z[2])
        if msg_id == M.MAVLINK_MSG_ID_VIBRATION:
            return self.sensors.vibration_message()
        if msg_id == M.MAVLINK_MSG_ID_BATTERY_STATUS:
            return self.sensors.battery_message()
        if msg_id == EscStatusMessage.id:
            return self.sensors.esc_status_message()
        if msg_id == EscInfoMessage.id:
            return self.sensors.esc_info_message()
        if msg_id == M.MAVLINK_MSG_ID_HOME_POSITION:
            return home_position(int(wall_s * 1e6))
        return None


def home_position(time_usec: int) -> mavlink.MAVLink_home_position_message:
    # No GPS: home is the arming point, the local origin, at 0 lat/lon/alt.
    return M.MAVLink_home_position_message(0, 0, 0, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, time_usec)


def autopilot_version() -> mavlink.MAVLink_autopilot_version_message:
    caps = (M.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE)
    version = (1 << 24) | (15 << 16) | (0 << 8) | 0xFF  # PX4-style 1.15.0 release: tools gate features on it
    return M.MAVLink_autopilot_version_message(caps, version, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 1)


PROTOCOL_VERSION_ID = 300


class ProtocolVersionMessage(mavlink.MAVLink_message):
    """PROTOCOL_VERSION (#300), framed here: MAVLink deprecated it (2025-11) and pymavlink's common
    dialect no longer has it, but QGroundControl still asks a PX4 vehicle for it and falls back to
    MAVLink 1 when refused. Fields and CRC extra (217) as the message definition."""

    id = PROTOCOL_VERSION_ID
    msgname = "PROTOCOL_VERSION"
    fieldnames = ["version", "min_version", "max_version", "spec_version_hash", "library_version_hash"]
    ordered_fieldnames = fieldnames
    fieldtypes = ["uint16_t", "uint16_t", "uint16_t", "uint8_t", "uint8_t"]
    fielddisplays_by_name: dict[str, str] = {}
    fieldenums_by_name: dict[str, str] = {}
    fieldunits_by_name: dict[str, str] = {}
    native_format = bytearray(b"<HHHBB")
    orders = [0, 1, 2, 3, 4]
    lengths = [1, 1, 1, 8, 8]
    array_lengths = [0, 0, 0, 8, 8]
    crc_extra = 217
    unpacker = struct.Struct("<HHH8B8B")
    instance_field = None
    instance_offset = -1

    def __init__(self, version: int, min_version: int, max_version: int, spec_version_hash: list[int],
                 library_version_hash: list[int]) -> None:
        mavlink.MAVLink_message.__init__(self, self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self._instance_field = None
        self._instance_offset = -1
        self.version, self.min_version, self.max_version = version, min_version, max_version
        self.spec_version_hash, self.library_version_hash = list(spec_version_hash), list(library_version_hash)

    def pack(self, mav: mavlink.MAVLink, force_mavlink1: bool = False) -> bytes:
        payload = self.unpacker.pack(self.version, self.min_version, self.max_version, *self.spec_version_hash,
                                     *self.library_version_hash)
        return bytes(self._pack(mav, self.crc_extra, payload, force_mavlink1=force_mavlink1))


def protocol_version() -> ProtocolVersionMessage:
    return ProtocolVersionMessage(200, 100, 200, [0] * 8, [0] * 8)
