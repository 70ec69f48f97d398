"""One MAVLink-over-UDP link: socket, parser, encoder, peers, tlog, counters.

The daemon binds an ephemeral local port, sends to the configured remote
(127.0.0.1:<port>, PX4's habit) and answers whoever talks back: every peer
heard in the last ``PEER_TTL_S`` gets what the link sends, so several ground
stations can share a port. Every valid frame in and out is appended to a
``.tlog`` (pymavlink's format: 8-byte big-endian microseconds, then the raw
frame), readable by mavlogdump.py and MAVExplorer; garbage is not logged, as
it would desynchronise a reader (the format has no record length).

Parsing never raises out of ``parse``: malformed input is counted in
``rejected`` (reported as SYS_STATUS errors_comm), by reason in ``reasons``,
and logged at a bounded rate. Each datagram is parsed from a clean parser
buffer: a truncated frame is rejected, never merged with the next datagram
(which may come from another peer). Datagrams over ``MAX_DATAGRAM_BYTES`` are
rejected unparsed, and at most ``MAX_PEERS`` addresses get telemetry at once.
With ``enable_signing`` the link signs what it sends and verifies what it
parses (autopilot/mavlink/signing.py); the parser object is kept for the life of the
link, because it holds the per-stream replay timestamps.
"""

from __future__ import annotations

import asyncio
import logging
import re
import struct
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, Protocol

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.signing import SignedMAVLink

log = logging.getLogger(__name__)

PEER_TTL_S = 10.0
MAX_PEERS = 32
MAX_DATAGRAM_BYTES = 2048  # a MAVLink 2 frame is at most 280 bytes
_REASON_END = re.compile(r"[0-9.<:'(]")  # pymavlink's reasons end in numbers: keep the kind
Addr = tuple[str, int]


class _Sink:
    """File-like object for pymavlink's encoder: we send the bytes ourselves."""

    def write(self, data: bytes) -> None:  # pragma: no cover - pymavlink only calls it when send() is used
        pass


class MavLink:
    """Framing state and tlog for one link; transport is attached by ``UdpTransport``."""

    def __init__(self, name: str, system_id: int, component_id: int, tlog_path: Path | None) -> None:
        self.name = name
        self.mav = mavlink.MAVLink(_Sink(), srcSystem=system_id, srcComponent=component_id)
        self.mav.robust_parsing = True
        self._parser = mavlink.MAVLink(_Sink(), srcSystem=system_id, srcComponent=component_id)
        self._parser.robust_parsing = True
        self.signed = False
        self.received = 0
        self.rejected = 0
        self.reasons: Counter[str] = Counter()
        self.sent = 0
        self._last_reject_log = -1e9
        self._tlog: IO[bytes] | None = tlog_path.open("ab") if tlog_path is not None else None
        self._tlog_dirty = False

    def enable_signing(self, key: bytes, link_id: int) -> None:
        """Sign every frame sent on this link; parse with signature checks (the policy is the caller's)."""
        sysid, compid = self.mav.srcSystem, self.mav.srcComponent
        self.mav = SignedMAVLink(_Sink(), key, link_id, srcSystem=sysid, srcComponent=compid)
        self._parser = SignedMAVLink(_Sink(), key, link_id, sign_outgoing=False, srcSystem=sysid,
                                     srcComponent=compid)
        self.signed = True

    # -- tlog -----------------------------------------------------------------
    def log_frame(self, data: bytes) -> None:
        """Append one frame (sent or received) to this link's tlog, stamped with the wall clock."""
        if self._tlog is not None:
            self._tlog.write(struct.pack(">Q", int(time.time() * 1e6)) + data)
            self._tlog_dirty = True

    def flush(self) -> None:
        if self._tlog is not None and self._tlog_dirty:
            self._tlog.flush()
            self._tlog_dirty = False

    def close(self) -> None:
        if self._tlog is not None:
            self._tlog.flush()
            self._tlog.close()
            self._tlog = None

    # -- parsing ----------------------------------------------------------------
    def parse(self, data: bytes) -> list[Any]:
        """All valid messages in a datagram (each logged to the tlog); garbage is counted, never raised."""
        if len(data) > MAX_DATAGRAM_BYTES:
            self.reject("oversized datagram")
            return []
        p = self._parser
        if self.signed:
            p.stamp()
        before = self.rejected
        try:
            msgs = p.parse_buffer(data) or []
        except Exception as exc:  # pymavlink raises a zoo of types on hostile bytes
            self.reject(f"unparseable datagram ({type(exc).__name__})")
            msgs = []
        if p.buf_len() > 0:
            self.reject("truncated frame")
        # A datagram is a whole number of frames: never carry a fragment over to the next one.
        p.buf, p.buf_index, p.expected_length, p.have_prefix_error = bytearray(), 0, mavlink.HEADER_LEN_V1 + 2, False
        good = []
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                self.reject("bad frame: " + _REASON_END.split(str(m.reason), 1)[0].strip())
            else:
                good.append(m)
                self.log_frame(m.get_msgbuf())
        self.received += len(good)
        if not good and data and self.rejected == before:
            self.reject("no frame in datagram")
        return good

    def accept_decoded(self, data: bytes) -> None:
        """A frame the fast path decoded itself (autopilot/mavlink/codec.py): logged and counted as received."""
        self.log_frame(data)
        self.received += 1

    def reject(self, why: str, detail: str = "") -> None:
        """Count one rejected frame under ``why`` (a fixed category); ``detail`` only goes to the log."""
        self.rejected += 1
        self.reasons[why] += 1
        now = time.monotonic()
        if now - self._last_reject_log > 1.0:
            self._last_reject_log = now
            log.warning("%s link: rejected input: %s%s (%d so far)", self.name, why, f" ({detail})" if detail else "",
                        self.rejected)

    def pack(self, msg: Any) -> bytes:
        if self.signed:
            self.mav.stamp()
        data: bytes = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        return data


class FrameTransport(Protocol):
    """What the daemon needs of a link's transport: UDP (``UdpTransport``) or the sim link's TCP client
    (autopilot/mavlink/tcp_link.py)."""

    link: MavLink

    def send_bytes(self, data: bytes, to: Addr | None = None) -> None: ...
    def send(self, msg: Any, to: Addr | None = None) -> None: ...
    def socket_fileno(self) -> int: ...  # -1 when there is no socket (yet)
    def local_port(self) -> int: ...  # 0 when there is no socket (yet)
    def close(self) -> None: ...


class SocketInfo:
    """What a FrameTransport says of its asyncio transport (``self.transport``, None without a socket), and
    ``send`` through its ``send_bytes``: shared by UDP and the sim link's TCP client."""

    transport: asyncio.BaseTransport | None
    link: MavLink

    def send_bytes(self, data: bytes, to: Addr | None = None) -> None:
        raise NotImplementedError

    def send(self, msg: Any, to: Addr | None = None) -> None:
        self.send_bytes(self.link.pack(msg), to)

    def socket_fileno(self) -> int:
        sock = self.transport.get_extra_info("socket") if self.transport is not None else None
        return sock.fileno() if sock is not None else -1

    def local_port(self) -> int:
        name = self.transport.get_extra_info("sockname") if self.transport is not None else None
        return int(name[1]) if name else 0


class UdpTransport(SocketInfo, asyncio.DatagramProtocol):
    """asyncio UDP endpoint feeding a handler and fanning sends out to peers."""

    def __init__(self, link: MavLink, default_remote: Addr | None,
                 on_datagram: Callable[[bytes, Addr], None], clock: Callable[[], float] = time.monotonic) -> None:
        self.link = link
        self.default_remote = default_remote
        self.peers: dict[Addr, float] = {}
        self._on_datagram = on_datagram
        self._clock = clock
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: Addr) -> None:
        now = self._clock()
        if addr in self.peers or len(self.peers) < MAX_PEERS or self._prune(now):
            self.peers[addr] = now
        try:
            self._on_datagram(data, addr)
        except Exception:  # a handler bug must not take the link (or the daemon) down
            self.link.reject("handler error")
            log.exception("%s link: error handling a datagram from %s", self.link.name, addr)

    def error_received(self, exc: Exception) -> None:
        # ICMP port unreachable when nobody listens yet: normal before a GCS starts.
        log.debug("%s link: %s", self.link.name, exc)

    def _prune(self, now: float) -> bool:
        """Forget peers silent for PEER_TTL_S; True if there is room for a new one."""
        for a in [a for a, t in self.peers.items() if now - t > PEER_TTL_S]:
            del self.peers[a]
        return len(self.peers) < MAX_PEERS

    def targets(self) -> list[Addr]:
        self._prune(self._clock())
        if self.peers:
            return list(self.peers)
        return [self.default_remote] if self.default_remote is not None else []

    def send_bytes(self, data: bytes, to: Addr | None = None) -> None:
        if self.transport is None:
            return
        self.link.log_frame(data)
        for addr in ([to] if to is not None else self.targets()):
            self.transport.sendto(data, addr)
            self.link.sent += 1

    def close(self) -> None:
        if self.transport is not None:
            self.transport.close()


async def open_udp(link: MavLink, bind: Addr, default_remote: Addr | None,
                   on_datagram: Callable[[bytes, Addr], None]) -> UdpTransport:
    loop = asyncio.get_running_loop()
    _, proto = await loop.create_datagram_endpoint(
        lambda: UdpTransport(link, default_remote, on_datagram), local_addr=bind)
    return proto
