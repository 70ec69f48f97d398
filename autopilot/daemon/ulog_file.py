"""The ULog file format (PX4's, docs.px4.io dev_log/ulog_file_format), written with ``struct`` and nothing else.

A file is a 16-byte header (magic ``ULog`` 01 12 35, version 1, the start timestamp in us), then messages,
each ``uint16 size, uint8 type`` followed by ``size`` bytes:

    B flag bits      first after the header: 8 compat, 8 incompat flag bytes, 3 appended offsets (all 0)
    F format         "name:type field;type field;..." (the first field is ``uint64_t timestamp``)
    I info           key "type name" and its value (sys_name, ver_hw, ...)
    P parameter      "int32_t NAME" or "float NAME" and its value: in the definitions the values at the
                     file's start, in the data section a change at the last timestamp read
    A add logged     a subscription: multi id, message id, format name
    D data           message id, then the format's fields packed without padding
    L logging        level '0'..'7' (syslog: MAVLink's MAV_SEVERITY numbers), timestamp, text

Everything little-endian. Whole messages only are ever handed to the file (``UlogFile.write``), so a
file cut where a flush ended (SIGKILL) ends on a message boundary and reads to its last flush.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

MAGIC = b"ULog\x01\x12\x35"
VERSION = 1
_HEAD = struct.Struct("<HB")
MAX_MESSAGE = 0xFFFF  # size is uint16
# ULog's basic types and their struct codes (sizes as C's).
STRUCT_CODES = {"int8_t": "b", "uint8_t": "B", "int16_t": "h", "uint16_t": "H", "int32_t": "i", "uint32_t": "I",
                "int64_t": "q", "uint64_t": "Q", "float": "f", "double": "d", "bool": "?", "char": "c"}
PARAM_INT = "int32_t"
PARAM_FLOAT = "float"
_I32 = (-(2**31), 2**31 - 1)


def message(kind: bytes, body: bytes) -> bytes:
    """One message: its header (size, type) and ``body``."""
    if len(body) > MAX_MESSAGE:
        raise ValueError(f"ULog message {kind!r} of {len(body)} bytes: at most {MAX_MESSAGE}")
    return _HEAD.pack(len(body), kind[0]) + body


def file_header(start_us: int) -> bytes:
    return MAGIC + bytes((VERSION,)) + struct.pack("<Q", max(0, start_us))


def flag_bits() -> bytes:
    """No compat or incompat flags, no appended data."""
    return message(b"B", bytes(16) + struct.pack("<3Q", 0, 0, 0))


def _key(type_name: str, key: str) -> bytes:
    k = f"{type_name} {key}".encode("ascii")
    if len(k) > 255:
        raise ValueError(f"ULog key {key!r}: longer than 255 bytes")
    return bytes((len(k),)) + k


def info_string(key: str, value: str) -> bytes:
    v = value.encode("utf-8")
    return message(b"I", _key(f"char[{len(v)}]", key) + v)


def info_uint32(key: str, value: int) -> bytes:
    return message(b"I", _key("uint32_t", key) + struct.pack("<I", value & 0xFFFFFFFF))


def info_int32(key: str, value: int) -> bytes:
    return message(b"I", _key("int32_t", key) + struct.pack("<i", value))


def parameter(name: str, value: float, kind: str) -> bytes:
    """A P message: ``kind`` is PARAM_INT or PARAM_FLOAT (what PX4 stores and pyulog reads)."""
    if kind == PARAM_INT:
        v = int(value) if math.isfinite(value) else 0
        return message(b"P", _key(PARAM_INT, name) + struct.pack("<i", max(_I32[0], min(_I32[1], v))))
    return message(b"P", _key(PARAM_FLOAT, name) + struct.pack("<f", value))


def add_logged(msg_id: int, multi_id: int, name: str) -> bytes:
    return message(b"A", struct.pack("<BH", multi_id, msg_id) + name.encode("ascii"))


def logging(level: int, timestamp_us: int, text: str) -> bytes:
    """An L message; ``level`` a syslog / MAV_SEVERITY number 0 (emergency) .. 7 (debug)."""
    lvl = ord("0") + max(0, min(7, level))
    return message(b"L", struct.pack("<BQ", lvl, max(0, timestamp_us)) + text.encode("utf-8", "replace"))



def _struct_code(ctype: str) -> str:
    """``float[3]`` -> ``3f``; KeyError for a type ULog does not have."""
    if ctype.endswith("]"):
        base, n = ctype[:-1].split("[")
        return f"{int(n)}{STRUCT_CODES[base]}"
    return STRUCT_CODES[ctype]


@dataclass(frozen=True)
class Topic:
    """A logged message format and its subscription: ``fields`` after the leading ``uint64_t timestamp``.

    ``codes`` is the struct format of one D message with its header (size, 'D', msg_id, timestamp, the
    fields): topics logged together pack in one ``struct.pack`` of their concatenated codes, since the
    little-endian standard sizes have no padding between them."""

    name: str
    fields: tuple[tuple[str, str], ...]  # (ULog type, field name)
    msg_id: int

    @property
    def format_message(self) -> bytes:
        spec = "".join(f"{t} {n};" for t, n in (("uint64_t", "timestamp"), *self.fields))
        return message(b"F", f"{self.name}:{spec}".encode("ascii"))

    @property
    def payload_size(self) -> int:
        return struct.calcsize("<HQ" + "".join(_struct_code(t) for t, _ in self.fields))

    @property
    def codes(self) -> str:
        return "HBHQ" + "".join(_struct_code(t) for t, _ in self.fields)

    def head(self) -> tuple[int, int, int]:
        """The values before the timestamp in ``codes``: size, 'D', msg_id."""
        return self.payload_size, ord("D"), self.msg_id

    def data(self, timestamp_us: int, *values: object) -> bytes:
        """One D message, arrays' elements flattened into ``values`` (not for the hot path: there the packer
        holds a compiled ``struct.Struct``)."""
        return struct.pack("<" + self.codes, *self.head(), timestamp_us, *values)

    def field_names(self) -> list[str]:
        """The names pyulog gives the columns: arrays as ``name[i]``."""
        out = ["timestamp"]
        for t, n in self.fields:
            if t.endswith("]"):
                out.extend(f"{n}[{i}]" for i in range(int(t[:-1].split("[")[1])))
            else:
                out.append(n)
        return out


def definitions(start_us: int, info: Sequence[bytes], topics: Sequence[Topic], params: Sequence[bytes]) -> bytes:
    """Header and definitions section, then the subscriptions that open the data section."""
    parts = [file_header(start_us), flag_bits(), *info, *(t.format_message for t in topics), *params]
    parts.extend(add_logged(t.msg_id, 0, t.name) for t in topics)
    return b"".join(parts)


class UlogFile:
    """Bytes of whole messages queued by ``write``, written out and flushed by ``flush`` (at most once a second
    by the daemon's tick, and on close), so the control step never waits on the disk."""

    def __init__(self, path: Path, first: bytes) -> None:
        self.path = path
        self._fh: IO[bytes] | None = path.open("wb")
        self._parts: list[bytes] = [first]
        self.bytes_written = 0
        self.flush()  # the definitions on disk at once: a file killed before its first second still reads

    @property
    def open(self) -> bool:
        return self._fh is not None

    def write(self, data: bytes) -> None:
        self._parts.append(data)

    def flush(self) -> None:
        if self._fh is None or not self._parts:
            return
        parts, self._parts = self._parts, []
        data = b"".join(parts)
        self._fh.write(data)
        self._fh.flush()
        self.bytes_written += len(data)

    def close(self) -> None:
        self.flush()
        if self._fh is not None:
            self._fh.close()
            self._fh = None
