"""The sim link over TCP, as PX4 connects to a simulator: we are the client, the simulator listens (4560).

Gazebo Classic's mavlink_interface, jMAVSim, AirSim and RotorPy's PX4 bridge
listen on TCP 4560 and PX4's simulator_mavlink connects to them. As PX4
does, ``TcpClientLink.run`` makes a fresh socket with TCP_NODELAY (a 60-byte
HIL_ACTUATOR_CONTROLS must not wait for Nagle's 40 ms) and connects, and
retries until the simulator is up; it logs PX4's two lines ("Waiting for
simulator to accept connection on TCP port N", "Simulator connected on TCP
port N."). PX4 retries every 500 us with a busy loop; here every
``RETRY_S``, because the retry shares an event loop (which rounds its
timers to whole milliseconds anyway) and two cores with the ground links.
Unlike PX4, a lost connection is retried the same way, so a restarted
simulator is picked up as on UDP. A peer that accepts and hangs up before
sending one MAVLink frame (something else on the port, a proxy) is retried
with a doubling pause up to ``RETRY_MAX_S`` and said once, not once a try.

The byte stream is reframed (autopilot/mavlink/framing.py): each complete
frame, and each run of junk between frames, is handed to ``on_frame`` as one
datagram would be, with the simulator's address, so the sim link's per-
datagram code runs unchanged; junk is counted on the link as rejected
input. ``frames_waiting`` says a read delivered several samples at once (the
simulator ran ahead while we were busy): the ground loop then starts no
work between them, as it does when the UDP socket holds a datagram.

Send side: ``send_bytes`` writes to the connection if there is one and
drops the frame (counted) otherwise, as UDP would; asyncio buffers what the
kernel does not take at once, so a frame is never cut short on the wire.
"""

from __future__ import annotations

import asyncio
import logging
import socket
from collections.abc import Callable

from autopilot.mavlink.framing import FrameSplitter
from autopilot.mavlink.link import Addr, MavLink, SocketInfo

log = logging.getLogger(__name__)
RETRY_S = 0.05
RETRY_MAX_S = 1.0  # backoff ceiling for a peer that accepts and hangs up without a frame (not a simulator)
CONNECT_TIMEOUT_S = 1.0  # a host that drops SYNs would otherwise hold a stop for the kernel's ~2 min
WRITE_BUFFER_HIGH = 64 * 1024  # beyond this the simulator is not reading: drop frames rather than queue seconds


class _Conn(asyncio.Protocol):
    def __init__(self, owner: TcpClientLink) -> None:
        self.owner = owner
        self.closed = asyncio.get_running_loop().create_future()

    def data_received(self, data: bytes) -> None:
        self.owner.deliver(data)

    def connection_lost(self, exc: Exception | None) -> None:
        if not self.closed.done():
            self.closed.set_result(exc)


class TcpClientLink(SocketInfo):
    """One TCP connection to the simulator at a time, re-made whenever it is lost, until ``stop``."""

    def __init__(self, link: MavLink, remote: Addr, on_frame: Callable[[bytes, Addr], None],
                 on_connected: Callable[[int], None] | None = None) -> None:
        self.link = link
        self.remote = remote
        self._on_frame = on_frame
        self._on_connected = on_connected
        self.splitter = FrameSplitter()
        self.transport: asyncio.Transport | None = None
        self.peer: Addr = remote
        self.connects = 0
        self.dropped_unconnected = 0
        self.frames_waiting = 0  # frames of the current read not yet handed on

    # -- receive --------------------------------------------------------------------------------------------
    def deliver(self, data: bytes) -> None:
        """One read from the stream: each frame (or junk run) to the handler, in order; never raises."""
        items = self.splitter.feed(data)
        self.frames_waiting = len(items)
        for item in items:
            self.frames_waiting -= 1
            try:
                self._on_frame(item, self.peer)
            except Exception:  # a handler bug must not take the link (or the daemon) down
                self.link.reject("handler error")
                log.exception("%s link: error handling a frame from %s", self.link.name, self.peer)
        self.frames_waiting = 0

    # -- send -----------------------------------------------------------------------------------------------
    def send_bytes(self, data: bytes, to: Addr | None = None) -> None:
        tr = self.transport
        if tr is None or tr.is_closing() or tr.get_write_buffer_size() > WRITE_BUFFER_HIGH:
            self.dropped_unconnected += 1
            return
        self.link.log_frame(data)
        tr.write(data)
        self.link.sent += 1

    def close(self) -> None:
        if self.transport is not None:
            self.transport.close()
            self.transport = None

    # -- lifecycle ------------------------------------------------------------------------------------------
    async def run(self, stop: asyncio.Event) -> None:
        """Connect, serve the connection until it is lost, retry; until ``stop`` is set."""
        loop = asyncio.get_running_loop()
        host, port = self.remote
        log.info("Waiting for simulator to accept connection on TCP port %d", port)
        stopping = asyncio.ensure_future(stop.wait())  # owned: cancelled and awaited below
        pause, quiet = RETRY_S, False  # quiet: the last connection gave no frame, and we said so
        try:
            while not stop.is_set():
                conn = await self._connect(loop, quiet)
                if conn is None:
                    await asyncio.wait([stopping], timeout=pause)
                    continue
                frames = self.splitter.frames
                await asyncio.wait([stopping, conn.closed], return_when=asyncio.FIRST_COMPLETED)
                self.close()
                if stop.is_set():
                    break
                if self.splitter.frames > frames:
                    pause, quiet = RETRY_S, False
                    log.warning("simulator closed the TCP connection; waiting for it on TCP port %d", port)
                    continue
                if not quiet:
                    log.warning("%s:%d accepted and closed without a MAVLink frame: not a simulator? retrying "
                                "every <= %g s", host, port, RETRY_MAX_S)
                pause, quiet = min(2.0 * pause, RETRY_MAX_S), True
                await asyncio.wait([stopping], timeout=pause)
        finally:
            stopping.cancel()
            await asyncio.gather(stopping, return_exceptions=True)
            self.close()

    async def _connect(self, loop: asyncio.AbstractEventLoop, quiet: bool = False) -> _Conn | None:
        host, port = self.remote
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setblocking(False)
        try:
            await asyncio.wait_for(loop.sock_connect(sock, (host, port)), CONNECT_TIMEOUT_S)
            transport, conn = await loop.create_connection(lambda: _Conn(self), sock=sock)
        except (OSError, TimeoutError) as exc:  # refused while the simulator is not up yet: normal
            sock.close()
            log.debug("sim link: connect to %s:%d: %s", host, port, exc)
            return None
        self.transport = transport
        self.splitter.reset()
        peer = transport.get_extra_info("peername")
        self.peer = (str(peer[0]), int(peer[1])) if peer else self.remote
        self.connects += 1
        log.log(logging.DEBUG if quiet else logging.INFO, "Simulator connected on TCP port %d.", port)
        if self._on_connected is not None:
            self._on_connected(self.socket_fileno())
        return conn
