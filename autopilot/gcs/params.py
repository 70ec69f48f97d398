"""The MAVLink parameter protocol from the ground side: read one, set one (checked echo), list all.

Wire encoding is PX4's (the daemon advertises PARAM_ENCODE_BYTEWISE): REAL32
values travel as the float32 itself, integer types as their int32 bytes
reinterpreted as a float. A PARAM_SET must carry the parameter's own type,
so ``set_value`` reads the parameter first. The vehicle echoes every
PARAM_SET with the stored value: accepted means the echo equals the value
we sent as float32 (bit for bit); a refused set is echoed unchanged with a
STATUSTEXT saying why, an unknown name gets only the STATUSTEXT.
"""

from __future__ import annotations

import asyncio
import logging
import math
import struct
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs.connection import MavEndpoint
from autopilot.gcs.errors import BadValue, Refused, WaitTimeout

M = mavlink
log = logging.getLogger(__name__)
READ_RESEND_S = 1.0
READ_GIVE_UP_S = 3.0  # the daemon answers a known name at once: silence this long means "no such parameter"
LIST_QUIET_S = 0.5  # no PARAM_VALUE for this long during a list: re-request the missing indices
NAME_MAX_LEN = 16
_F32 = struct.Struct("<f")
_I32 = struct.Struct("<i")


@dataclass(frozen=True, slots=True)
class Param:
    name: str
    value: float | int
    param_type: int  # MAV_PARAM_TYPE
    index: int
    count: int

    @property
    def is_int(self) -> bool:
        return self.param_type != M.MAV_PARAM_TYPE_REAL32

    @property
    def type_name(self) -> str:
        return M.enums["MAV_PARAM_TYPE"][self.param_type].name.removeprefix("MAV_PARAM_TYPE_")


def float32(x: float) -> float:
    return float(_F32.unpack(_F32.pack(x))[0])


def _name(raw: Any) -> str:
    if isinstance(raw, (bytes, bytearray)):
        raw = bytes(raw).decode("ascii", "replace")
    return str(raw).split("\0", 1)[0].strip()


def decode(msg: Any) -> Param:
    if msg.param_type == M.MAV_PARAM_TYPE_REAL32:
        value: float | int = float(msg.param_value)
    else:
        value = int(_I32.unpack(_F32.pack(msg.param_value))[0])
    return Param(_name(msg.param_id), value, msg.param_type, msg.param_index, msg.param_count)


def _is_value_of(name: str) -> Any:
    return lambda m: m.get_type() == "PARAM_VALUE" and _name(m.param_id) == name


async def get(link: MavEndpoint, name: str, timeout_s: float) -> Param:
    """PARAM_REQUEST_READ by name; Refused if the vehicle does not know it."""
    target = link.target_system, 1
    give_up_s = min(timeout_s, READ_GIVE_UP_S)
    waited_s = 0.0
    while True:
        link.send(M.MAVLink_param_request_read_message(*target, name.encode("ascii"), -1))
        try:
            return decode(await link.wait_for(_is_value_of(name), min(READ_RESEND_S, give_up_s - waited_s),
                                              f"PARAM_VALUE {name}"))
        except WaitTimeout:
            waited_s += READ_RESEND_S
            if waited_s >= give_up_s:
                raise Refused(f"{name}: no such parameter (no PARAM_VALUE within {give_up_s:g} s)") from None


async def get_value(link: MavEndpoint, name: str, timeout_s: float) -> float:
    return float((await get(link, name, timeout_s)).value)


def wire_value(current: Param, text: str) -> tuple[float, float | int]:
    """(param_value to send, value we expect stored) for ``text``; BadValue if it does not fit the type."""
    try:
        number = float(text)
    except ValueError:
        raise BadValue(f"{current.name}: not a number: {text!r}") from None
    if not math.isfinite(number):
        raise BadValue(f"{current.name}: value must be finite: {text!r}")
    if current.is_int:
        if not number.is_integer() or abs(number) >= 2**31:
            raise BadValue(f"{current.name} is {current.type_name}: value must be an integer, got {text!r}")
        as_int = int(number)
        return float(_F32.unpack(_I32.pack(as_int))[0]), as_int
    try:
        stored = float32(number)
    except OverflowError:
        raise BadValue(f"{current.name}: {text!r} does not fit a float32") from None
    return stored, stored


def same(echo: Param, expected: float | int) -> bool:
    if echo.is_int:
        return echo.value == expected
    return _F32.pack(float(echo.value)) == _F32.pack(float(expected))


async def set_value(link: MavEndpoint, name: str, text: str, timeout_s: float) -> Param:
    """PARAM_SET, checking the echo; Refused (with the vehicle's reason) when the value was not stored."""
    current = await get(link, name, timeout_s)
    wire, expected = wire_value(current, text)
    mark = link.rx_count
    link.send(M.MAVLink_param_set_message(link.target_system, 1, name.encode("ascii"), wire, current.param_type))
    echo_msg = await link.wait_for(_is_value_of(name), timeout_s, f"the PARAM_VALUE echo of {name}")
    echo = decode(echo_msg)
    if not same(echo, expected):
        reason = await link.warning_after(mark)
        raise Refused(f"{name} = {text} refused" + (f": {reason}" if reason else f" (still {echo.value})"))
    return echo


async def list_all(link: MavEndpoint, timeout_s: float) -> list[Param]:
    """Every parameter, in index order: PARAM_REQUEST_LIST, then PARAM_REQUEST_READ by index for the gaps."""
    target = link.target_system, 1
    got: dict[int, Param] = {}
    count: list[int] = []
    arrived = asyncio.Event()

    def on_message(m: Any) -> None:
        if m.get_type() == "PARAM_VALUE":
            p = decode(m)
            if 0 <= p.index < p.count:
                got[p.index] = p
                count[:] = [p.count]
                arrived.set()

    remove = link.add_listener(on_message)
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    try:
        link.send(M.MAVLink_param_request_list_message(*target))
        while not count or len(got) < count[0]:
            left = deadline - loop.time()
            if left <= 0.0:
                have = f"{len(got)} of {count[0]}" if count else "none"
                raise WaitTimeout(f"timed out after {timeout_s:g} s listing parameters ({have} received)")
            arrived.clear()
            try:
                await asyncio.wait_for(arrived.wait(), min(LIST_QUIET_S, left))
                continue
            except TimeoutError:
                pass
            if not count:
                link.send(M.MAVLink_param_request_list_message(*target))
                continue
            missing = [i for i in range(count[0]) if i not in got]
            log.debug("re-requesting %d missing parameters", len(missing))
            for i in missing:
                link.send(M.MAVLink_param_request_read_message(*target, b"", i))
    finally:
        remove()
    return [got[i] for i in range(count[0])]
