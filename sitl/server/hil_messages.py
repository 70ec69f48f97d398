"""Sim-link messages of the served plant: plant state / ImuSample <-> MAVLink 2 bytes.

Owns the conversion at the protocol edge and nothing else (no sockets, no
clocks). Outgoing: HIL_SENSOR on the hot path through the bare codec
(autopilot/mavlink/codec.py), HIL_STATE_QUATERNION, BATTERY_STATUS (the pack, when
the plant models one) and HEARTBEAT through pymavlink (not hot), ESC_STATUS framed here from its definition (common.xml
id 291, CRC_EXTRA 10: pymavlink 2.4.50's common dialect lacks it, so its
parsers read the frame as UNKNOWN_291, valid and unused). Incoming: HIL_ACTUATOR_CONTROLS through the fast
decoder, everything else through pymavlink's parser, one datagram at a time
with no state carried between datagrams (a truncated frame cannot merge
with the next one).

All messages share one sequence counter, as MAVLink numbers a component's
packets on a link. Frames on the wire are NED/FRD like the plant, so only
units and layout change here.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.codec import HilActuatorControls, crc_mcrf4xx, decode_hil_actuator_controls, encode_hil_sensor
from sitl.plant.battery import Pack
from sitl.plant.esc_telemetry import Rpm4
from sitl.plant.rotors import MOTORS_OFF, Motors, clip01  # clip01: the plant's policy, NaN and +inf -> 0
from sitl.plant.sensors import HOME_ALT_AMSL_M, ImuSample
from sitl.plant.state import PlantState

SYSID = 1
COMPID = 51  # MAV_COMP_ID_USER27; the daemon is 1/1
MODE_FLAG_SAFETY_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED  # 128
# HIL_SENSOR_UPDATED_FLAGS: accel xyz (0-2), gyro xyz (3-5), mag xyz (6-8), abs pressure (9),
# pressure alt (11), temperature (12). Not 10: differential pressure is not simulated.
FIELDS_UPDATED = 0x1FF | (1 << 9) | (1 << 11) | (1 << 12)
# Geodetic home of the NED origin for HIL_STATE_QUATERNION (PX4 SITL's default lat/lon); its altitude
# AMSL is the barometer model's, sitl/plant/sensors.py HOME_ALT_AMSL_M.
HOME_LAT_DEG = 47.397742
HOME_LON_DEG = 8.545594
EARTH_RADIUS_M = 6_378_137.0
_F32_MAX = 3.4028234663852886e38
MSG_ID_ESC_STATUS = 291
CRC_EXTRA_ESC_STATUS = 10
# ESC_STATUS payload in wire (size-sorted) order: time_usec, rpm[4], voltage[4], current[4], index.
ESC_STATUS_PAYLOAD = struct.Struct("<Q4i4f4fB")  # 57 bytes
_V2_HEADER = struct.Struct("<BBBBBBBHB")  # magic, len, incompat, compat, seq, sysid, compid, msgid lo16, hi8
_ESC_EXTRA = bytes((CRC_EXTRA_ESC_STATUS,))
_I32 = (-(2**31), 2**31 - 1)
ZERO4 = (0.0, 0.0, 0.0, 0.0)
_INF = math.inf


def _f32(x: float) -> float:
    """A value struct can pack as float32: non-real or non-finite -> 0, huge -> clamped."""
    if not isinstance(x, (int, float)):  # e.g. complex from a power of a negative number
        return 0.0
    if not -_INF < x < _INF:
        return 0.0
    return max(-_F32_MAX, min(_F32_MAX, float(x)))


def _int(x: float, lo: int, hi: int) -> int:
    if not -_INF < x < _INF:
        return 0
    return max(lo, min(hi, int(round(x))))


def motors_from(act: HilActuatorControls) -> tuple[Motors, bool, bool]:
    """(motor commands in [0, 1], armed, any non-finite) from ``controls[0..3]`` and ``mode``.

    Disarmed -> all zero. A non-finite channel is zeroed (PX4 uses NaN for
    "motor off"), an out-of-range one clipped.
    """
    c = act.controls
    c0, c1, c2, c3 = c[0], c[1], c[2], c[3]
    bad = not (-_INF < c0 < _INF and -_INF < c1 < _INF and -_INF < c2 < _INF and -_INF < c3 < _INF)
    if not act.mode & MODE_FLAG_SAFETY_ARMED:
        return MOTORS_OFF, False, bad
    return (clip01(c0), clip01(c1), clip01(c2), clip01(c3)), True, bad


@dataclass(frozen=True, slots=True)
class Incoming:
    """One received datagram, classified."""

    actuator: HilActuatorControls | None  # the last HIL_ACTUATOR_CONTROLS in it, if any
    valid: bool  # held at least one well-formed MAVLink message


_GARBAGE = Incoming(None, False)
_OTHER = Incoming(None, True)


class HilCodec:
    """Encodes the plant's outgoing messages and classifies incoming datagrams."""

    def __init__(self, sysid: int = SYSID, compid: int = COMPID) -> None:
        self.sysid, self.compid = sysid, compid
        self.seq = 0
        self._mav = mavlink.MAVLink(None, sysid, compid)
        self._parser = mavlink.MAVLink(None, sysid, compid)
        self._parser.robust_parsing = True

    def _next_seq(self) -> int:
        seq = self.seq
        self.seq = (seq + 1) & 0xFF
        return seq

    def _pack(self, msg: mavlink.MAVLink_message) -> bytes:
        self._mav.seq = self._next_seq()
        return bytes(msg.pack(self._mav))

    def sensor(self, time_usec: int, s: ImuSample) -> bytes:
        """HIL_SENSOR of ``s`` at simulation time ``time_usec``."""
        seq = self._next_seq()
        try:
            return encode_hil_sensor(seq, self.sysid, self.compid, time_usec, s.accel_m_s2, s.gyro_rad_s,
                                     s.mag_gauss, s.pressure_hpa, 0.0, s.baro_alt_m, s.temperature_c,
                                     FIELDS_UPDATED)
        except (OverflowError, struct.error, TypeError):  # a diverged plant must not kill the link
            a, g, m = s.accel_m_s2, s.gyro_rad_s, s.mag_gauss
            return encode_hil_sensor(seq, self.sysid, self.compid, time_usec,
                                     (_f32(a[0]), _f32(a[1]), _f32(a[2])), (_f32(g[0]), _f32(g[1]), _f32(g[2])),
                                     (_f32(m[0]), _f32(m[1]), _f32(m[2])), _f32(s.pressure_hpa), 0.0,
                                     _f32(s.baro_alt_m), _f32(s.temperature_c), FIELDS_UPDATED)

    def esc_status(self, time_usec: int, rpm: Rpm4, voltage_v: tuple[float, float, float, float] = ZERO4,
                   current_a: tuple[float, float, float, float] = ZERO4) -> bytes:
        """ESC_STATUS of ESCs 1-4 (index 0) at ``time_usec``: rpm as reported, voltage and current (0: not
        measured). MAVLink 2, trailing zero bytes of the payload dropped, as pymavlink frames."""
        payload = ESC_STATUS_PAYLOAD.pack(max(0, int(time_usec)), *(_int(r, *_I32) for r in rpm),
                                          *(_f32(v) for v in voltage_v), *(_f32(c) for c in current_a), 0)
        body = payload.rstrip(b"\x00") or b"\x00"
        head = _V2_HEADER.pack(0xFD, len(body), 0, 0, self._next_seq(), self.sysid, self.compid,
                               MSG_ID_ESC_STATUS & 0xFFFF, MSG_ID_ESC_STATUS >> 16)
        frame = head + body
        return frame + struct.pack("<H", crc_mcrf4xx(_ESC_EXTRA, crc_mcrf4xx(frame[1:])))

    def state_quaternion(self, time_usec: int, state: PlantState, accel_body_m_s2: tuple[float, float, float]) -> bytes:
        """HIL_STATE_QUATERNION: ground truth; position as lat/lon/alt about the home point."""
        x, y, z = state.pos_ned_m
        vx, vy, vz = state.vel_ned_m_s
        lat = HOME_LAT_DEG + math.degrees(x / EARTH_RADIUS_M) if -_INF < x < _INF else HOME_LAT_DEG
        coslat = math.cos(math.radians(HOME_LAT_DEG))
        lon = HOME_LON_DEG + math.degrees(y / (EARTH_RADIUS_M * coslat)) if -_INF < y < _INF else HOME_LON_DEG
        speed = math.sqrt(vx * vx + vy * vy + vz * vz) if all(-_INF < v < _INF for v in (vx, vy, vz)) else 0.0
        mg = 1000.0 / 9.80665
        i16, i32 = (-32768, 32767), (-(2**31), 2**31 - 1)
        msg = mavlink.MAVLink_hil_state_quaternion_message(
            time_usec, [_f32(c) for c in state.q], *(_f32(w) for w in state.rate_rad_s),
            _int(lat * 1e7, *i32), _int(lon * 1e7, *i32), _int((HOME_ALT_AMSL_M - z) * 1000.0, *i32),
            _int(vx * 100.0, *i16), _int(vy * 100.0, *i16), _int(vz * 100.0, *i16),
            _int(speed * 100.0, 0, 65535), _int(speed * 100.0, 0, 65535),
            *(_int(a * mg, *i16) for a in accel_body_m_s2))
        return self._pack(msg)

    def battery_status(self, pack: Pack, charge: float, current_a: float) -> bytes:
        """BATTERY_STATUS of the pack: per-cell terminal voltage (mV), current (cA), charge used (mAh) since the
        pack's starting charge, state of charge (%), as a battery monitor would report it."""
        cells = int(pack.cells)
        cell_mv = _int(pack.terminal_v(charge, current_a) * 1000.0 / cells, 0, 65534)
        volts = [cell_mv] * min(cells, 10) + [65535] * (10 - min(cells, 10))
        used_mah = (pack.charge_start - charge) / pack.inv_charge_as / 3.6  # A s -> mA h
        msg = mavlink.MAVLink_battery_status_message(
            0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 32767, volts,
            _int(current_a * 100.0, -32768, 32767), _int(used_mah, -(2**31), 2**31 - 1), -1,
            _int(charge * 100.0, 0, 100))
        return self._pack(msg)

    def heartbeat(self) -> bytes:
        msg = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GENERIC, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                mavlink.MAV_STATE_ACTIVE, 3)
        return self._pack(msg)

    def classify(self, datagram: bytes) -> Incoming:
        """Fast path for a lone HIL_ACTUATOR_CONTROLS frame, pymavlink for anything else."""
        act = decode_hil_actuator_controls(datagram)
        if act is not None:
            return Incoming(act, True)
        return self._slow(datagram)

    def _slow(self, datagram: bytes) -> Incoming:
        p = self._parser
        p.buf, p.buf_index, p.expected_length, p.have_prefix_error = bytearray(), 0, mavlink.HEADER_LEN_V1 + 2, False
        try:
            msgs = p.parse_buffer(datagram) or []
        except Exception:  # pymavlink raises assorted errors on hostile input; all mean garbage
            return _GARBAGE
        act = None
        valid = False
        for m in msgs:
            kind = m.get_type()
            if kind == "BAD_DATA" or kind.startswith("UNKNOWN"):
                continue
            valid = True
            if kind == "HIL_ACTUATOR_CONTROLS":
                h = m.get_header()
                act = HilActuatorControls(h.seq, h.srcSystem, h.srcComponent, int(m.time_usec),
                                          tuple(float(c) for c in m.controls), int(m.mode), int(m.flags))
        if act is not None:
            return Incoming(act, True)
        return _OTHER if valid else _GARBAGE
