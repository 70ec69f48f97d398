"""The plant's socket, UDP or TCP, behind the few calls the serving loops make of it.

The loops (sitl/server/lockstep.py, free_run.py) were written for a UDP
socket: ``recvfrom`` one datagram, ``sendto`` the peer, ``settimeout``,
``setblocking``, and ``select`` on it. ``UdpPlantSocket`` is that socket
(a subclass, so the hot calls stay C calls); ``TcpPlantSocket`` (``serve
--tcp``) offers the same calls over a TCP listener, as Gazebo Classic's
mavlink_interface, jMAVSim and RotorPy's PX4 bridge listen on 4560 for PX4:

- it listens on the configured port (0 = ephemeral, announced as for UDP)
  and takes one controller connection at a time, with TCP_NODELAY; when
  that connection closes, the next one waiting is taken (a restarted
  daemon), and its address becomes the peer, as a new UDP sender does;
- the byte stream is reframed (autopilot/mavlink/framing.py): ``recvfrom``
  returns one frame, or one run of junk (which the loops count as garbage),
  so the loops' per-datagram code runs unchanged;
- ``pending()`` is true while frames already read wait to be returned: a
  loop must not ``select`` then, as the kernel has nothing more for it;
- ``sendto`` writes the frame whole (``sendall``) on the connection, within
  ``SEND_TIMEOUT_S``: a controller that stops reading for that long is
  dropped (logged) rather than let the plant block or send half a frame;
  with no connection the frame is dropped, as UDP would drop it.
"""

from __future__ import annotations

import logging
import select
import socket
import time
from collections import deque
from typing import Any, Protocol

from autopilot.mavlink.framing import FrameSplitter

log = logging.getLogger(__name__)
Addr = tuple[str, int]
SEND_TIMEOUT_S = 1.0
_RECV_BYTES = 65536


class PlantSocket(Protocol):
    """The calls the loops make of the plant's socket."""

    def recvfrom(self, bufsize: int, /) -> tuple[bytes, Any]: ...
    def settimeout(self, timeout: float | None, /) -> None: ...
    def setblocking(self, flag: bool, /) -> None: ...
    def fileno(self) -> int: ...
    def pending(self) -> bool: ...
    def close(self) -> None: ...


class UdpPlantSocket(socket.socket):
    """The UDP socket the loops were written for."""

    def __init__(self) -> None:
        super().__init__(socket.AF_INET, socket.SOCK_DGRAM)

    def pending(self) -> bool:
        return False  # one datagram per recvfrom: the kernel holds what is waiting


class TcpPlantSocket:
    """A TCP listener that reads as a datagram socket: one frame per ``recvfrom``."""

    def __init__(self) -> None:
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._conn: socket.socket | None = None
        self._peer: Addr | None = None
        self._frames: deque[bytes] = deque()
        self._splitter = FrameSplitter()
        self._timeout: float | None = None  # as socket.settimeout: None blocks, 0 never waits
        self.connections = 0

    # -- what a socket offers -------------------------------------------------------------------------------
    def bind(self, addr: Addr) -> None:
        self._listener.bind(addr)
        self._listener.listen(4)

    def getsockname(self) -> Addr:
        name = self._listener.getsockname()
        return str(name[0]), int(name[1])

    def settimeout(self, timeout: float | None) -> None:
        self._timeout = timeout

    def setblocking(self, flag: bool) -> None:
        self._timeout = None if flag else 0.0

    def fileno(self) -> int:
        """What to select on: the connection, or the listener while there is none."""
        return (self._conn or self._listener).fileno()

    def pending(self) -> bool:
        return bool(self._frames)

    def recvfrom(self, bufsize: int = _RECV_BYTES) -> tuple[bytes, Addr]:
        """The next frame (or junk run) and the controller's address; TimeoutError / BlockingIOError as a
        socket with this timeout would raise."""
        deadline = None if self._timeout is None else time.monotonic() + self._timeout
        while not self._frames:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            if not select.select((self.fileno(),), (), (), left)[0]:
                if self._timeout == 0.0:
                    raise BlockingIOError("no frame waiting")
                raise TimeoutError("timed out")
            if self._conn is None:
                self._accept()
            else:
                self._read()
        assert self._peer is not None  # frames only come from a connection
        return self._frames.popleft(), self._peer

    def sendto(self, data: bytes, addr: Addr | None) -> int:
        conn = self._conn
        if conn is None:
            return 0
        try:
            conn.sendall(data)
        except TimeoutError:
            log.warning("controller %s:%d has not read for %.0f s: connection dropped", *self._peer_or_none(),
                        SEND_TIMEOUT_S)
            self._drop()
            raise
        return len(data)

    def close(self) -> None:
        self._drop()
        self._listener.close()

    # -- the connection -------------------------------------------------------------------------------------
    def _peer_or_none(self) -> Addr:
        return self._peer or ("?", 0)

    def _accept(self) -> None:
        conn, addr = self._listener.accept()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.settimeout(SEND_TIMEOUT_S)  # for sendall only: recv runs after select said it will not wait
        self._conn, self._peer = conn, (str(addr[0]), int(addr[1]))
        self._splitter.reset()
        self.connections += 1
        log.info("controller connected over TCP from %s:%d", *self._peer)

    def _read(self) -> None:
        assert self._conn is not None
        try:
            data = self._conn.recv(_RECV_BYTES)
        except OSError as exc:
            log.info("controller connection lost: %s", exc)
            data = b""
        if not data:
            log.info("controller %s:%d closed the connection; waiting for the next", *self._peer_or_none())
            self._drop()
            return
        self._frames.extend(self._splitter.feed(data))

    def _drop(self) -> None:
        if self._conn is not None:
            self._conn.close()
        self._conn = None
        self._frames.clear()
