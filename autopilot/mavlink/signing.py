"""MAVLink 2 message signing on the GCS and API links: the key file, pymavlink's signer made safe, the policy.

Key: ``--signing-key FILE`` holding 32 raw bytes or 64 hex digits (whitespace
around them ignored). The file must be a regular file that neither group nor
others may access (mode 0600 or stricter), as ssh insists for private keys:
anything else refuses to start. The key file is the only way to provision a
key: SETUP_SIGNING is always refused (and counted), signed or not, because a
key that could be changed over the air would need its own trusted channel and
persistence; to rotate, replace the file and restart the daemon.

The crypto is pymavlink's (SHA-256, 48-bit truncated tag, ``MAVLinkSigning``).
Its replay protection has two holes that ``SignedMAVLink`` closes:

* ``check_signature`` records a stream's timestamp *before* it checks the tag,
  so one forged frame carrying a far-future timestamp would lock the real
  ground station out of its own stream. Here a failed check restores it.
* A new stream is refused when its timestamp is more than a minute behind
  ``signing.timestamp``, but on a parser that never sends, that stays 0 and
  any old recording passes. Here it follows the wall clock (10 us units since
  2015-01-01, as the spec defines), and so does every outgoing timestamp
  (pymavlink only adds 1 per frame, which falls behind real time).

Within a stream (link id, system id, component id) a timestamp must increase;
a stream first seen with a timestamp over a minute old is refused, so a
recording replayed later is refused, as the spec intends.

Policy (``SigningGate``): with a key set, only read-only requests may arrive
unsigned (PARAM_REQUEST_LIST/READ, PING, TIMESYNC); everything else
(COMMAND_LONG/INT, SET_ATTITUDE_TARGET, PARAM_SET, MANUAL_CONTROL,
RC_CHANNELS_OVERRIDE, SETUP_SIGNING...) must carry a good signature or is
refused and counted by reason. Unsigned (or foreign, below) heartbeats are
ignored, not counted, so they cannot keep the GCS-loss failsafe from firing; telemetry still flows
to whoever sends anything. ``--gcs-sysids`` additionally limits everything but
the read-only requests to the listed system ids, with or without a key. The
daemon's side of the sim link stays unsigned (the plant holds no key); a
plant that signs its own frames has them checked against this key when one
is set, and ignored otherwise (autopilot/daemon/sim_frames.py).
"""

from __future__ import annotations

import os
import stat
import time
from collections import Counter
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

M = mavlink
KEY_LEN = 32
EPOCH_2015_S = 1420070400  # MAVLink signing timestamps count 10 us units from 2015-01-01 00:00 UTC
TS_PER_S = 100_000
READ_ONLY = frozenset({"PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PING", "TIMESYNC"})


class SigningKeyError(ValueError):
    """The key file is missing, unsafe or malformed (the daemon refuses to start)."""


def load_key(path: Path) -> bytes:
    """The 32-byte secret from ``path`` (raw or 64 hex digits); SigningKeyError if unsafe or malformed."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise SigningKeyError(f"{path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise SigningKeyError(f"{path}: not a regular file")
    if st.st_mode & 0o077:
        raise SigningKeyError(f"{path}: mode {stat.S_IMODE(st.st_mode):04o} lets group/others read it; "
                              f"chmod 600 {path}")
    data = path.read_bytes()
    if len(data) == KEY_LEN:
        key = data
    else:
        text = data.strip()
        try:
            key = bytes.fromhex(text.decode("ascii")) if len(text) == 2 * KEY_LEN else b""
        except (UnicodeDecodeError, ValueError):
            key = b""
        if len(key) != KEY_LEN:
            raise SigningKeyError(f"{path}: must hold {KEY_LEN} raw bytes or {2 * KEY_LEN} hex digits")
    if not any(key):
        raise SigningKeyError(f"{path}: an all-zero key means 'signing off' in MAVLink")
    return key


def now_timestamp(wall_s: float | None = None) -> int:
    """The current signing timestamp (10 us since 2015-01-01)."""
    return int(((time.time() if wall_s is None else wall_s) - EPOCH_2015_S) * TS_PER_S)


def _frame_timestamp(msgbuf: bytes | bytearray) -> int:
    return int.from_bytes(bytes(msgbuf[-12:-6]), "little")


class SignedMAVLink(mavlink.MAVLink):
    """pymavlink's MAVLink with a signing key, the replay holes closed and wall-clock timestamps."""

    def __init__(self, file: Any, key: bytes, link_id: int = 0, sign_outgoing: bool = True,
                 accept_unsigned: bool = True, **kw: Any) -> None:
        super().__init__(file, **kw)
        self.robust_parsing = True
        s = self.signing
        s.secret_key = key
        s.link_id = link_id
        s.sign_outgoing = sign_outgoing
        s.timestamp = now_timestamp()
        # Accept unsigned and badly signed frames at the parser when asked: the caller's policy decides,
        # reading msg.get_signed() and ``signature_failure``; otherwise pymavlink refuses them (BAD_DATA).
        s.allow_unsigned_callback = (lambda mav, msg_id: True) if accept_unsigned else None
        self._failure = ""

    def stamp(self) -> None:
        """Bring the signing clock up to the wall clock (call before packing or parsing)."""
        self.signing.timestamp = max(self.signing.timestamp, now_timestamp())

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:  # noqa: N803
        key = (msgbuf[-13], srcSystem, srcComponent)
        streams = self.signing.stream_timestamps
        before = streams.get(key)
        self.stamp()
        ok = bool(super().check_signature(msgbuf, srcSystem, srcComponent))
        if not ok:
            if before is None:
                streams.pop(key, None)
            else:
                streams[key] = before
            ts = _frame_timestamp(msgbuf)
            self._failure = ("replayed" if before is not None and ts <= before else
                             "too old" if before is None and ts + 60 * TS_PER_S < self.signing.timestamp else
                             "bad signature")
        return ok

    def decode(self, msgbuf: bytearray) -> Any:
        self._failure = ""
        m = super().decode(msgbuf)
        m.signature_failure = self._failure  # "" when the frame was unsigned or its signature was good
        return m

    def send(self, mavmsg: Any, force_mavlink1: bool = False) -> None:
        self.stamp()
        super().send(mavmsg, force_mavlink1=force_mavlink1)


class SigningGate:
    """Which parsed messages may act on the vehicle; refusals counted by reason."""

    def __init__(self, signed: bool, allowed_sysids: frozenset[int] | None = None) -> None:
        self.signed = signed
        self.allowed_sysids = allowed_sysids
        self.refused: Counter[str] = Counter()
        self.ignored_heartbeats = 0

    @property
    def active(self) -> bool:
        return self.signed or self.allowed_sysids is not None

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())

    def check(self, msg: Any) -> str:
        """"" to admit ``msg``; else why it is refused ("ignore" for an unsigned heartbeat: drop, don't count)."""
        kind = msg.get_type()
        if kind in READ_ONLY:
            return ""
        foreign = self.allowed_sysids is not None and msg.get_srcSystem() not in self.allowed_sysids
        unsigned = self.signed and not msg.get_signed()
        if kind == "HEARTBEAT" and (foreign or unsigned):
            self.ignored_heartbeats += 1
            return "ignore"
        if foreign:
            return self._refuse("system id not allowed", f"system id {msg.get_srcSystem()} not allowed")
        if kind == "SETUP_SIGNING":
            return self._refuse("setup signing", "SETUP_SIGNING: keys come from the key file only")
        if unsigned:
            why = getattr(msg, "signature_failure", "") or "unsigned"
            return self._refuse(why, why)
        return ""

    def _refuse(self, reason: str, text: str) -> str:
        self.refused[reason] += 1
        return text
