"""What the serving loops use of the server: ``LockstepHost`` and ``FreeRunHost``, typing protocols.

The loops (sitl/server/lockstep.py, sitl/server/free_run.py) own what they
hold between datagrams; the server (sitl/server/serve.py ``PlantServer``)
owns the socket, the peer, the heartbeat, the counters, the truth log and
the impaired links, and hands itself to a loop as one of these. Each
protocol lists exactly what its loop reads or calls, so a loop depends on
this small surface rather than on the server class (which imports the loops:
naming it here would close a cycle), and a test could drive a loop with a
stand-in. Attributes are read-only properties except ``sim_link``, which
the lockstep loop creates at the first armed answer.
"""

from __future__ import annotations

from typing import Any, Protocol

from sitl.plant.link_fates import SimTimeLink
from sitl.plant.rotors import Motors
from sitl.plant.sensors import ImuSample
from sitl.plant.sim_plant import SimPlant
from sitl.server.config import ServeConfig
from sitl.server.hil_messages import HilCodec
from sitl.server.lossy_link import LossyLink
from sitl.server.plant_socket import PlantSocket
from sitl.server.stats import Stats


class LoopHost(Protocol):
    """What both loops use: the plant, the options, the socket and its peer, the counters."""

    @property
    def sim(self) -> SimPlant: ...
    @property
    def cfg(self) -> ServeConfig: ...  # speed, impairment
    @property
    def codec(self) -> HilCodec: ...
    @property
    def sock(self) -> PlantSocket: ...  # UDP, or TCP reframed to one frame per recvfrom (serve --tcp)
    @property
    def stats(self) -> Stats: ...
    @property
    def peer(self) -> tuple[str, int] | None: ...
    @property
    def stop_requested(self) -> bool: ...  # set by SIGINT / SIGTERM

    def new_peer(self, addr: tuple[str, int]) -> None:
        """A datagram came from ``addr``, not from the peer: it is the peer now."""

    def heartbeat_if_due(self, now: float) -> None:
        """Send a HEARTBEAT if one is due at ``now`` (time.monotonic)."""

    def send_sample(self, imu: ImuSample) -> None:
        """The step's HIL_SENSOR (and HIL_STATE_QUATERNION when one is due)."""

    def step_plant(self, motors: Motors, armed: bool) -> None:
        """One physics step with ``motors`` held, logged to the truth log."""


class LockstepHost(LoopHost, Protocol):
    """The lockstep loop also resends, measures round trips and impairs the link in simulated time."""

    sim_link: SimTimeLink | None  # the loop creates it at the first armed answer when impaired

    @property
    def next_heartbeat_s(self) -> float: ...  # read before calling heartbeat_if_due, once per datagram
    @property
    def rtt_ns(self) -> list[int]: ...  # appended: HIL_SENSOR out -> answer in, per step
    @property
    def rtt_tx_s(self) -> list[float]: ...  # appended: when each measured sample was sent

    def resend_sample(self, imu: ImuSample) -> None:
        """Send the current sample's HIL_SENSOR again (and its ESC_STATUS, if the plant sends them)."""


class FreeRunHost(LoopHost, Protocol):
    """The free-running loop also drains the wall-clock impaired links."""

    @property
    def tx(self) -> LossyLink[bytes] | None: ...  # plant -> controller, when impaired
    @property
    def rx(self) -> LossyLink[Any] | None: ...  # controller -> plant, when impaired

    def sendto(self, data: bytes) -> None:
        """Send ``data`` to the peer now, past the impaired link (what it has let through)."""
