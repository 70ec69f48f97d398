"""MAVLink 1 and 2 frames out of a byte stream (a TCP sim link), with junk kept apart and counted.

A TCP link is a byte stream: one read may hold half a frame, several
frames, or junk between frames. ``FrameSplitter.feed`` takes whatever a
read returned and gives back, in order, each complete frame and each run of
junk, as separate byte strings, so the callers' per-datagram code (the fast
decoders, pymavlink's parser, the counters) applies unchanged: a frame reads
as a one-frame datagram, a junk run as a datagram of garbage.

A candidate frame starts at a magic byte (0xFD MAVLink 2, 0xFE MAVLink 1)
and is accepted only when its message id is in the table, its length fits
that message, its incompat flags are known and its CRC checks (with the
message's CRC_EXTRA). Anything else costs one byte of junk and the scan
resumes at the next byte, so a false magic byte inside junk or inside a
corrupt frame never swallows the good frames behind it: the scan waits for
more bytes only while a candidate that passed the header checks is
incomplete (at most one 280-byte frame). Message ids outside the table are
junk too: we could not check their CRC, and a random 0xFD followed by an
unknown id would otherwise hold up to 280 bytes of good frames behind it.

Pure: no I/O, no clocks. The default table is pymavlink's common dialect
plus ESC_STATUS, which pymavlink 2.4.50 lacks (autopilot/mavlink/codec.py).
"""

from __future__ import annotations

from collections.abc import Mapping

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.codec import (
    CRC_EXTRA_ESC_STATUS,
    CRC_LEN,
    ESC_PAYLOAD_LEN,
    HEADER_LEN,
    HEADER_LEN_V1,
    IFLAG_SIGNED,
    MAGIC_V1,
    MAGIC_V2,
    MSG_ID_ESC_STATUS,
    SIGNATURE_LEN,
    crc_mcrf4xx,
)

MsgTable = Mapping[int, tuple[int, int]]  # message id -> (CRC_EXTRA, longest payload)


def common_dialect_table() -> dict[int, tuple[int, int]]:
    """Every message of pymavlink's common dialect, plus ESC_STATUS."""
    table = {mid: (int(cls.crc_extra), int(cls.unpacker.size)) for mid, cls in mavlink.mavlink_map.items()}
    table[MSG_ID_ESC_STATUS] = (CRC_EXTRA_ESC_STATUS, ESC_PAYLOAD_LEN)
    return table


class FrameSplitter:
    """Frames and junk runs out of a stream; ``junk_bytes`` counts what was skipped."""

    def __init__(self, table: MsgTable | None = None) -> None:
        self._table = table if table is not None else common_dialect_table()
        self._buf = bytearray()
        self.junk_bytes = 0
        self.frames = 0

    @property
    def buffered(self) -> int:
        """Bytes held back: the start of a frame still arriving."""
        return len(self._buf)

    def reset(self) -> None:
        """A new connection: nothing of the old stream belongs to it."""
        self._buf.clear()

    def feed(self, data: bytes) -> list[bytes]:
        buf = self._buf
        buf += data
        out: list[bytes] = []
        n = len(buf)
        i = junk = 0  # buf[junk:i] is junk not yet handed out
        while i < n:
            b = buf[i]
            if b != MAGIC_V2 and b != MAGIC_V1:
                # Jump to the next magic byte: junk is scanned by find(), not byte by byte in Python.
                nxt = [k for k in (buf.find(MAGIC_V2, i), buf.find(MAGIC_V1, i)) if k >= 0]
                i = min(nxt) if nxt else n
                continue
            size = self._candidate(buf, i, n)
            if size is None:  # not a frame: this byte is junk
                i += 1
                continue
            if size == 0:  # a plausible frame, still arriving
                break
            if junk < i:
                out.append(bytes(buf[junk:i]))
                self.junk_bytes += i - junk
            out.append(bytes(buf[i:i + size]))
            self.frames += 1
            i += size
            junk = i
        if junk < i:
            out.append(bytes(buf[junk:i]))
            self.junk_bytes += i - junk
        del buf[:i]
        return out

    def _candidate(self, buf: bytearray, i: int, n: int) -> int | None:
        """The length of the valid frame at ``buf[i]``; 0 if it may be one but is incomplete; None if not."""
        v2 = buf[i] == MAGIC_V2
        head = HEADER_LEN if v2 else HEADER_LEN_V1
        if n - i < head:
            return 0
        plen = buf[i + 1]
        if v2:
            flags = buf[i + 2]
            if flags & ~IFLAG_SIGNED:
                return None
            msg_id = buf[i + 7] | buf[i + 8] << 8 | buf[i + 9] << 16
        else:
            flags = 0
            msg_id = buf[i + 5]
        known = self._table.get(msg_id)
        if known is None or plen > known[1]:
            return None
        end = head + plen
        size = end + CRC_LEN + (SIGNATURE_LEN if flags else 0)
        if n - i < size:
            return 0
        crc = crc_mcrf4xx(bytes(buf[i + 1:i + end]) + bytes((known[0],)))
        if crc != buf[i + end] | buf[i + end + 1] << 8:
            return None
        return size
