"""ESC_STATUS (#291) and ESC_INFO (#290) as pymavlink messages: pymavlink 2.4.50's dialects lack both.

Fields, wire order and CRC_EXTRA as common.xml defines them (tests/test_telemetry_sensors.py recomputes
the CRC_EXTRA from these definitions). A ground station with a dialect that has them decodes them as usual;
pymavlink decodes them once the classes are put in its ``mavlink_map``, as the tests do.
"""

from __future__ import annotations

import struct
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

ESC_CONNECTION_TYPE_DSHOT = 5
INT16_MAX = 32767


class _Message(mavlink.MAVLink_message):
    """What pymavlink's encoder and decoder read from a message class, filled in by the subclasses."""

    id = 0
    msgname = ""
    fieldnames: list[str] = []
    ordered_fieldnames: list[str] = []
    fieldtypes: list[str] = []
    fielddisplays_by_name: dict[str, str] = {}
    fieldenums_by_name: dict[str, str] = {}
    fieldunits_by_name: dict[str, str] = {}
    native_format = bytearray(b"")
    orders: list[int] = []  # per declared field: its index in wire order
    lengths: list[int] = []  # per wire-order field: its array length (1 for a scalar)
    array_lengths: list[int] = []
    crc_extra = 0
    unpacker = struct.Struct("<")
    instance_field: str | None = None
    instance_offset = -1

    def __init__(self, *values: Any) -> None:
        mavlink.MAVLink_message.__init__(self, self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self._instance_field = None
        self._instance_offset = -1
        for name, v in zip(self.fieldnames, values):
            setattr(self, name, list(v) if isinstance(v, (list, tuple)) else v)

    def pack(self, mav: mavlink.MAVLink, force_mavlink1: bool = False) -> bytes:
        flat: list[Any] = []
        for name in self.ordered_fieldnames:
            v = getattr(self, name)
            flat.extend(v if isinstance(v, list) else [v])
        return bytes(self._pack(mav, self.crc_extra, self.unpacker.pack(*flat), force_mavlink1=force_mavlink1))


class EscStatusMessage(_Message):
    id = 291
    msgname = "ESC_STATUS"
    fieldnames = ["index", "time_usec", "rpm", "voltage", "current"]
    ordered_fieldnames = ["time_usec", "rpm", "voltage", "current", "index"]
    fieldtypes = ["uint8_t", "uint64_t", "int32_t", "float", "float"]
    fieldunits_by_name = {"time_usec": "us", "rpm": "rpm", "voltage": "V", "current": "A"}
    orders = [4, 0, 1, 2, 3]
    lengths = [1, 4, 4, 4, 1]
    array_lengths = [0, 4, 4, 4, 0]
    crc_extra = 10
    unpacker = struct.Struct("<Q4i4f4fB")


class EscInfoMessage(_Message):
    id = 290
    msgname = "ESC_INFO"
    fieldnames = ["index", "time_usec", "counter", "count", "connection_type", "info", "failure_flags",
                  "error_count", "temperature"]
    ordered_fieldnames = ["time_usec", "error_count", "counter", "failure_flags", "temperature", "index", "count",
                          "connection_type", "info"]
    fieldtypes = ["uint8_t", "uint64_t", "uint16_t", "uint8_t", "uint8_t", "uint8_t", "uint16_t", "uint32_t",
                  "int16_t"]
    fieldunits_by_name = {"time_usec": "us", "temperature": "cdegC"}
    orders = [5, 0, 2, 6, 7, 8, 3, 1, 4]
    lengths = [1, 4, 1, 4, 4, 1, 1, 1, 1]
    array_lengths = [0, 4, 0, 4, 4, 0, 0, 0, 0]
    crc_extra = 251
    unpacker = struct.Struct("<Q4IH4H4hBBBB")


def esc_status(time_usec: int, rpm: tuple[int, int, int, int], voltage_v: tuple[float, ...],
               current_a: tuple[float, ...]) -> EscStatusMessage:
    return EscStatusMessage(0, time_usec, list(rpm), list(voltage_v), list(current_a))


def esc_info(time_usec: int, counter: int, online: int) -> EscInfoMessage:
    """Four DShot ESCs; ``online`` the bitmap of those reporting; no failure, error or temperature data."""
    return EscInfoMessage(0, time_usec, counter & 0xFFFF, 4, ESC_CONNECTION_TYPE_DSHOT, online & 0xFF, [0] * 4,
                          [0] * 4, [INT16_MAX] * 4)

