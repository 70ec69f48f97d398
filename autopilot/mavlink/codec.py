"""A bare ``struct`` codec for the two hot sim-link messages, byte-identical to pymavlink.

HIL_SENSOR (plant -> daemon) and HIL_ACTUATOR_CONTROLS (daemon -> plant)
cross the sim link once per control step each; pymavlink costs ~4 µs to pack
and ~7 µs to parse one (shared/design/performance-notes.md), this ~1 µs.

Wire format: MAVLink 2, common dialect. A frame is

    0xFD len incompat compat seq sysid compid msgid(3, LE) payload crc(2, LE) [signature(13)]

with the payload's fields in pymavlink's size-sorted order, trailing zero
bytes stripped (at least one byte kept, as pymavlink and the C library do),
and the CRC-16/MCRF4XX (X.25) over everything after the magic plus the
message's CRC_EXTRA byte. The encoders write unsigned MAVLink 2.

Decoders accept exactly one complete frame of their message id with a valid
CRC and a payload no longer than the message's: MAVLink 2, unsigned or
signed (incompat flag 0x01: the 13 signature bytes after the CRC are not
checked here; ``is_signed`` tells the caller, whose policy it is, and
``signature_ok`` checks one against a key), or MAVLink 1

    0xFE len seq sysid compid msgid(1) payload crc(2, LE)

(third-party simulators may send either; a MAVLink 1 payload carries no
extension fields, which read as zero). They return ``None`` for anything
else (unknown incompat flags, other ids, extension bytes beyond the
message, truncated, corrupt, trailing data): the caller then falls back to
pymavlink's parser, which handles every other case.

Pure: no I/O, no clocks, no pymavlink import (the constants below are
pymavlink 2.4.50's common dialect; tests check them against it).
"""

from __future__ import annotations

import dataclasses
import hashlib
import hmac
import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

try:  # fastcrc's Rust CRC is ~20x the table loop below; both compute the same function
    from fastcrc.crc16 import mcrf4xx as _mcrf4xx
except ImportError:  # pragma: no cover - the project depends on fastcrc
    _mcrf4xx = None  # type: ignore[assignment]

_T = TypeVar("_T")
MAGIC_V2 = 0xFD
MAGIC_V1 = 0xFE
IFLAG_SIGNED = 0x01
HEADER_LEN = 10
HEADER_LEN_V1 = 6
CRC_LEN = 2
SIGNATURE_LEN = 13  # link id (1), timestamp (6, 10 us units), SHA-256 tag truncated to 6 bytes

MSG_ID_HIL_ACTUATOR_CONTROLS = 93
CRC_EXTRA_HIL_ACTUATOR_CONTROLS = 47
MSG_ID_HIL_SENSOR = 107
CRC_EXTRA_HIL_SENSOR = 108
MSG_ID_ESC_STATUS = 291  # the plant's rotor rpm before each HIL_SENSOR, when it has ESC telemetry
CRC_EXTRA_ESC_STATUS = 10

# Payloads in wire (size-sorted) order.
_ACT = struct.Struct("<QQ16fB")  # time_usec, flags, controls[16], mode
_SENS = struct.Struct("<QfffffffffffffIB")  # time_usec, acc, gyro, mag, abs/diff p, p_alt, temp, fields, id
_ESC = struct.Struct("<Q4i4f4fB")  # time_usec, rpm[4], voltage[4], current[4], index
_HEADER = struct.Struct("<BBBBBBBHB")  # magic, len, incompat, compat, seq, sysid, compid, msgid lo16, hi8
_CRC = struct.Struct("<H")
ACT_PAYLOAD_LEN = _ACT.size  # 81
SENS_PAYLOAD_LEN = _SENS.size  # 65
_ACT_PAD = bytes(ACT_PAYLOAD_LEN)
_SENS_PAD = bytes(SENS_PAYLOAD_LEN)
_ACT_EXTRA = bytes((CRC_EXTRA_HIL_ACTUATOR_CONTROLS,))
_SENS_EXTRA = bytes((CRC_EXTRA_HIL_SENSOR,))
# Bytes 7..9 of a MAVLink 2 frame: the 24-bit message id (a MAVLink 1 frame has its low byte only, at 5).
_ACT_ID = MSG_ID_HIL_ACTUATOR_CONTROLS.to_bytes(3, "little")
_SENS_ID = MSG_ID_HIL_SENSOR.to_bytes(3, "little")
ESC_PAYLOAD_LEN = _ESC.size  # 57
_ESC_PAD = bytes(ESC_PAYLOAD_LEN)
_ESC_EXTRA = bytes((CRC_EXTRA_ESC_STATUS,))
_ESC_ID = MSG_ID_ESC_STATUS.to_bytes(3, "little")


def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0x8408 if crc & 1 else crc >> 1
        table.append(crc)
    return tuple(table)


_TABLE = _crc_table()


def crc_mcrf4xx_table(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/MCRF4XX (reflected 0x1021, init 0xFFFF, no xorout), table-driven."""
    table = _TABLE
    for b in data:
        crc = (crc >> 8) ^ table[(crc ^ b) & 0xFF]
    return crc


def _crc_default(data: bytes, crc: int = 0xFFFF) -> int:
    return _mcrf4xx(data, crc)


crc_mcrf4xx = _crc_default if _mcrf4xx is not None else crc_mcrf4xx_table


@dataclass(frozen=True, slots=True)
class HilActuatorControls:
    seq: int
    sysid: int
    compid: int
    time_usec: int
    controls: tuple[float, ...]  # 16 normalised outputs; 0..3 = motors by output index
    mode: int  # MAV_MODE_FLAG bits; 128 = SAFETY_ARMED
    flags: int  # bit 0 = lockstep


@dataclass(frozen=True, slots=True)
class HilSensor:
    seq: int
    sysid: int
    compid: int
    time_usec: int
    acc: tuple[float, float, float]  # m/s^2 body FRD, specific force
    gyro: tuple[float, float, float]  # rad/s body FRD
    mag: tuple[float, float, float]  # gauss body FRD
    abs_pressure: float  # hPa
    diff_pressure: float  # hPa
    pressure_alt: float  # m
    temperature: float  # degC
    fields_updated: int  # HIL_SENSOR_UPDATED_FLAGS
    sensor_id: int


def _frame(seq: int, sysid: int, compid: int, msg_id: int, extra: bytes, payload: bytes) -> bytes:
    body = payload.rstrip(b"\x00") or b"\x00"
    head = _HEADER.pack(MAGIC_V2, len(body), 0, 0, seq, sysid, compid, msg_id & 0xFFFF, msg_id >> 16)
    frame = head + body
    return frame + _CRC.pack(crc_mcrf4xx(extra, crc_mcrf4xx(frame[1:])))


def encode_hil_sensor(seq: int, sysid: int, compid: int, time_usec: int,
                      acc3: tuple[float, float, float] | list[float], gyro3: tuple[float, float, float] | list[float],
                      mag3: tuple[float, float, float] | list[float], abs_pressure: float, diff_pressure: float,
                      pressure_alt: float, temperature: float, fields_updated: int, sensor_id: int = 0) -> bytes:
    """One HIL_SENSOR frame. Raises struct.error / OverflowError for values pymavlink cannot pack either."""
    payload = _SENS.pack(time_usec, acc3[0], acc3[1], acc3[2], gyro3[0], gyro3[1], gyro3[2],
                         mag3[0], mag3[1], mag3[2], abs_pressure, diff_pressure, pressure_alt, temperature,
                         fields_updated, sensor_id)
    return _frame(seq, sysid, compid, MSG_ID_HIL_SENSOR, _SENS_EXTRA, payload)


def encode_hil_actuator_controls(seq: int, sysid: int, compid: int, time_usec: int,
                                 controls16: tuple[float, ...] | list[float], mode: int, flags: int) -> bytes:
    """One HIL_ACTUATOR_CONTROLS frame; ``controls16`` must hold exactly 16 values."""
    if len(controls16) != 16:
        raise ValueError(f"HIL_ACTUATOR_CONTROLS needs 16 controls, got {len(controls16)}")
    payload = _ACT.pack(time_usec, flags, *controls16, mode)
    return _frame(seq, sysid, compid, MSG_ID_HIL_ACTUATOR_CONTROLS, _ACT_EXTRA, payload)


def _payload(datagram: bytes, msg_id: bytes, extra: bytes, full_len: int, pad: bytes) -> bytes | None:
    """The zero-padded payload if ``datagram`` is exactly one valid frame of ``msg_id`` (3 bytes, LE). MAVLink 2
    unsigned first, in the shape of the original check (our own plant's frames, the hot case); then
    ``_payload_other`` for signed MAVLink 2 and MAVLink 1."""
    n = len(datagram)
    plen = n - HEADER_LEN - CRC_LEN
    if (0 < plen <= full_len and datagram[0] == MAGIC_V2 and datagram[1] == plen and datagram[2] == 0
            and datagram[7:10] == msg_id):
        end = n - CRC_LEN
        if crc_mcrf4xx(datagram[1:end] + extra) != datagram[end] | (datagram[end + 1] << 8):
            return None
        if plen == full_len:
            return datagram[HEADER_LEN:end]
        return datagram[HEADER_LEN:end] + pad[plen:]
    return _payload_other(datagram, msg_id, extra, full_len, pad)


def _payload_other(datagram: bytes, msg_id: bytes, extra: bytes, full_len: int, pad: bytes) -> bytes | None:
    """Signed MAVLink 2 (the 13 signature bytes after the CRC are not checked here) or MAVLink 1."""
    n = len(datagram)
    if n < HEADER_LEN_V1 + 1 + CRC_LEN:
        return None
    magic, plen = datagram[0], datagram[1]
    if magic == MAGIC_V2:
        # Only the signed flag is known; wrong length or other message: not ours.
        end = HEADER_LEN + plen
        if (datagram[2] != IFLAG_SIGNED or n != end + CRC_LEN + SIGNATURE_LEN or plen < 1 or plen > full_len
                or datagram[7:10] != msg_id):
            return None
        start = HEADER_LEN
    elif magic == MAGIC_V1:
        end = HEADER_LEN_V1 + plen
        if n != end + CRC_LEN or plen < 1 or plen > full_len or msg_id[1:] != b"\x00\x00" or datagram[5] != msg_id[0]:
            return None
        start = HEADER_LEN_V1
    else:
        return None
    if crc_mcrf4xx(datagram[1:end] + extra) != datagram[end] | (datagram[end + 1] << 8):
        return None
    return datagram[start:end] + pad[plen:]


def is_signed(frame: bytes) -> bool:
    """A MAVLink 2 frame carrying a signature (the decoders accept it; the caller decides)."""
    return len(frame) > 2 and frame[0] == MAGIC_V2 and bool(frame[2] & IFLAG_SIGNED)


def signature_ok(frame: bytes, key: bytes) -> bool:
    """The signed ``frame``'s tag is SHA-256(key + frame up to the tag) truncated to 6 bytes (MAVLink 2
    signing). The timestamp is not checked for replay: that needs per-stream state, the caller's."""
    if not is_signed(frame) or len(frame) < HEADER_LEN + CRC_LEN + SIGNATURE_LEN:
        return False
    return hmac.compare_digest(hashlib.sha256(key + frame[:-6]).digest()[:6], frame[-6:])


def _fast_constructor(cls: type[_T]) -> Callable[..., _T]:
    """A positional constructor for a frozen slots dataclass that skips ``object.__setattr__`` by name.

    Same result as ``cls(*values)`` at about half the cost (0.45 vs 0.9 µs for seven
    fields): it stores through the slots' member descriptors, in straight-line code
    generated once here (the technique ``dataclasses`` itself uses for ``__init__``).
    """
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]  # a dataclass, by contract
    env: dict[str, object] = {"_new": object.__new__, "_cls": cls}
    env.update({f"_set_{n}": getattr(cls, n).__set__ for n in names})
    body = "".join(f"\n    _set_{n}(o, {n})" for n in names)
    exec(f"def make({', '.join(names)}):\n    o = _new(_cls){body}\n    return o", env)  # noqa: S102
    return env["make"]  # type: ignore[return-value]


_make_act = _fast_constructor(HilActuatorControls)
_make_sensor = _fast_constructor(HilSensor)


def decode_hil_actuator_controls(datagram: bytes) -> HilActuatorControls | None:
    """HIL_ACTUATOR_CONTROLS from one complete frame, or None (use pymavlink then)."""
    p = _payload(datagram, _ACT_ID, _ACT_EXTRA, ACT_PAYLOAD_LEN, _ACT_PAD)
    if p is None:
        return None
    v = _ACT.unpack(p)
    i = 4 if datagram[0] == MAGIC_V2 else 2  # seq, sysid, compid: after the MAVLink 2 or the MAVLink 1 header
    return _make_act(datagram[i], datagram[i + 1], datagram[i + 2], v[0], v[2:18], v[18], v[1])


def decode_hil_sensor(datagram: bytes) -> HilSensor | None:
    """HIL_SENSOR from one complete frame, or None (use pymavlink then)."""
    p = _payload(datagram, _SENS_ID, _SENS_EXTRA, SENS_PAYLOAD_LEN, _SENS_PAD)
    if p is None:
        return None
    v = _SENS.unpack(p)
    i = 4 if datagram[0] == MAGIC_V2 else 2  # seq, sysid, compid: after the MAVLink 2 or the MAVLink 1 header
    return _make_sensor(datagram[i], datagram[i + 1], datagram[i + 2], v[0], v[1:4], v[4:7], v[7:10],
                        v[10], v[11], v[12], v[13], v[14], v[15])


def decode_esc_status(datagram: bytes) -> tuple[int, int, tuple[int, int, int, int]] | None:
    """(time_usec, index, rpm of its four ESCs) from one complete ESC_STATUS frame, or None."""
    p = _payload(datagram, _ESC_ID, _ESC_EXTRA, ESC_PAYLOAD_LEN, _ESC_PAD)
    if p is None:
        return None
    v = _ESC.unpack(p)
    return v[0], v[13], (v[1], v[2], v[3], v[4])
