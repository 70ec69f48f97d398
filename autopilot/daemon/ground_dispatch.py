"""What one ground datagram does once the pump serves it: parse, admit, handle, route the replies.

Admission: with a signing key or a system-id allow-list, the gate
(autopilot/mavlink/signing.py) refuses state changes it cannot trust; each refusal is
counted there, logged, and said in a STATUSTEXT at most every
REFUSAL_TEXT_PERIOD_S. Routing: a COMMAND_ACK, or a reply with its own
destination, goes to the sender; a parameter list is queued as a lazy stream
for the sender (autopilot/daemon/ground_pump.py); anything else is broadcast on both
ground links. An accepted state-changing command is followed by a heartbeat
at once, because tools read mode and armed state from heartbeats.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.daemon.ground_pump import GroundPump, Stream
from autopilot.mavlink.command_handler import GcsHandler, ParamStream, statustext
from autopilot.mavlink.link import FrameTransport, MavLink
from autopilot.mavlink.signing import SigningGate
from autopilot.mavlink.telemetry import Schedule

log = logging.getLogger(__name__)
M = mavlink
STATE_COMMANDS = frozenset({M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_CMD_DO_SET_MODE, M.MAV_CMD_NAV_TAKEOFF,
                            M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_LOITER_UNLIM})
REFUSAL_TEXT_PERIOD_S = 2.0  # at most one STATUSTEXT per this about refused (unsigned...) messages


class GroundDispatch:
    def __init__(self, links: dict[str, MavLink], transports: dict[str, FrameTransport], gate: SigningGate,
                 handler: GcsHandler, schedules: dict[str, Schedule], pump: GroundPump,
                 heartbeat: Callable[[], Any], broadcast: Callable[[Any], None], wake: Callable[[], None]) -> None:
        self.links = links
        self.transports = transports  # filled once the sockets are open
        self.gate = gate
        self.handler = handler
        self.schedules = schedules
        self.pump = pump
        self._heartbeat = heartbeat
        self._broadcast = broadcast
        self._wake = wake  # the pump has work: serve it soon if no plant is stepping the loop
        self._last_refusal_text = -1e9

    def on_datagram(self, name: str, data: bytes, addr: tuple[str, int]) -> None:
        tr = self.transports[name]
        for msg in self.links[name].parse(data):
            if self.gate.active and not self._admit(name, msg):
                continue
            state_changed = False
            for reply, to in self.handler.handle(msg, self.schedules[name]):
                if isinstance(reply, ParamStream):
                    self.pump.stream(Stream(name, addr, reply.messages))
                    self._wake()
                elif reply.get_type() == "COMMAND_ACK" or to is not None:
                    tr.send(reply, to or addr)
                    state_changed |= (reply.get_type() == "COMMAND_ACK" and reply.result == M.MAV_RESULT_ACCEPTED
                                      and reply.command in STATE_COMMANDS)
                else:
                    self._broadcast(reply)
            if state_changed:
                # Waiting up to a second for the next heartbeat makes MAVSDK drop offboard and scripts lag.
                self._broadcast(self._heartbeat())

    def _admit(self, name: str, msg: Any) -> bool:
        why = self.gate.check(msg)
        if not why or why == "ignore":
            return not why
        now = time.monotonic()
        if now - self._last_refusal_text >= REFUSAL_TEXT_PERIOD_S:
            self._last_refusal_text = now
            text = f"Refused {msg.get_type()} from {msg.get_srcSystem()}: {why}"
            log.warning("%s link: %s (%d refused so far: %s)", name, text, self.gate.refused_total,
                        dict(self.gate.refused))
            self._broadcast(statustext(M.MAV_SEVERITY_WARNING, text))
        return False
