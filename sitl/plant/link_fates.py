"""The sim link's impairments and their fates in simulated time: ``Impairment``, ``SimTimeLink``.

``Impairment`` describes an impaired link (loss, delay, jitter, duplication,
reordering, an IMU stall) and is shared by both clocks: ``SimTimeLink`` here
decides the fates of samples and answers in simulated time, for the lockstep
SITL (sitl/server/lockstep.py) and the offline loop (sitl/eval/offline.py);
the wall-clock datagram link (sitl/server/lossy_link.py ``LossyLink``) acts
on the same description with sockets and a clock around it.

Pure like the rest of the plant: no sockets, no clock reads, seeded RNGs; so
a flight over an impaired link is deterministic whatever the machine's load,
and a test can assert what the link does to it. It sits in the plant package
because both eval and server may import plant, while eval may not import
server.
"""

from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class Impairment:
    """One link's impairments, as ``python -m sitl serve`` takes them (--loss, --delay-ms, ...; seeded)."""

    loss: float = 0.0
    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    dup: float = 0.0
    reorder: float = 0.0
    stall_at_s: float | None = None
    stall_ms: float = 100.0
    # --stall-after-arming: stall_at_s counts from the first armed command (lockstep), so a stall can be aimed
    # at a phase of a flight whose arming time depends on the ground station's pace; see ``anchored``.
    stall_from_arming: bool = False
    seed: int = 0

    @property
    def active(self) -> bool:
        return bool(self.loss or self.delay_ms or self.jitter_ms or self.dup or self.reorder
                    or self.stall_at_s is not None)

    def check(self) -> str:
        """"" if valid, else what is wrong."""
        for name in ("loss", "dup", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                return f"--{name} must be a probability in [0, 1], got {v!r}"
        for name in ("delay_ms", "jitter_ms", "stall_ms"):
            v = getattr(self, name)
            if not 0.0 <= v <= 10_000.0:
                return f"--{name.replace('_', '-')} must be in [0, 10000] ms, got {v!r}"
        if self.stall_at_s is not None and not self.stall_at_s >= 0.0:
            return f"--stall-at must be >= 0 s, got {self.stall_at_s!r}"
        return ""

    def anchored(self, armed_at_s: float) -> Impairment:
        """This impairment with an arming-relative stall placed in simulated time, armed at ``armed_at_s``."""
        if not self.stall_from_arming or self.stall_at_s is None:
            return self
        return replace(self, stall_at_s=armed_at_s + self.stall_at_s, stall_from_arming=False)

    def stalled(self, sim_t_s: float) -> bool:
        """True while the IMU stall holds back the plant's samples (never before an arming-relative one is
        ``anchored``)."""
        return (self.stall_at_s is not None and not self.stall_from_arming
                and self.stall_at_s <= sim_t_s < self.stall_at_s + self.stall_ms * 1e-3)


@dataclass
class SimLinkCounts:
    samples: int = 0  # samples the plant had to send (stalled ones not counted)
    samples_lost: int = 0
    answers_lost: int = 0
    ages: dict[int, int] = field(default_factory=dict)  # steps: how old the acting command's sample was -> count

    def late_fraction(self) -> float:
        """Of the steps over which a command acted, the share whose command answered an earlier sample."""
        total = sum(self.ages.values())
        return sum(n for age, n in self.ages.items() if age > 0) / total if total else 0.0


class SimTimeLink:
    """Loss, delay and jitter of the sim link in simulated time (lockstep SITL, offline loop).

    The sample of step k leaves the plant at t_k = k dt. It is lost with
    probability ``loss`` (the controller skips that step, and sees the next
    sample 2 dt after its last one), else it reaches the controller
    ``delay_ms`` + U(0, ``jitter_ms``) later, order kept; the controller
    answers at once (use ``delay_ms`` for its compute time). The answer is
    lost with probability ``loss``, else it reaches the plant ``delay_ms`` +
    U(0, ``jitter_ms``) after that, order kept. Over step j the plant applies
    the newest answer that had arrived by t_j + dt, the free-running plant's
    deadline (sitl/server/free_run.py), and holds the previous command otherwise: an
    answer that arrives more than a period after its sample acts a step late,
    one overtaken before it could act never acts. With 2 ms of jitter at
    500 Hz that is most answers. Each direction draws two numbers per
    datagram from its own seeded RNG, so the n-th sample's fate depends on
    the seed and n only. ``stall_at_s`` / ``stall_ms`` hold samples back as
    on the wall clock; duplication and reordering are wall-clock only.
    """

    def __init__(self, imp: Impairment, dt_s: float) -> None:
        self.imp = imp
        self.dt_s = dt_s
        self.counts = SimLinkCounts()
        self._tx = random.Random(imp.seed * 2)
        self._rx = random.Random(imp.seed * 2 + 1)
        self._last_tx_s = -math.inf
        self._last_rx_s = -math.inf
        self._at_controller_s: float | None = None  # arrival of the sample the controller is answering
        self._sample_k = -1
        self._arriving: deque[tuple[float, int, object]] = deque()  # (arrival s, sample k, command), in order
        self._acting_k: int | None = None

    def _one_way_s(self, rng: random.Random) -> float | None:
        lose, jitter = rng.random(), rng.random()
        if lose < self.imp.loss:
            return None
        return (self.imp.delay_ms + jitter * self.imp.jitter_ms) * 1e-3

    def sample_reaches_controller(self, k: int) -> bool:
        """Does step k's sample reach the controller? (If so, ``answer`` its command.)"""
        t = k * self.dt_s
        self._at_controller_s = None
        if self.imp.stalled(t):
            return False
        self.counts.samples += 1
        d = self._one_way_s(self._tx)
        if d is None:
            self.counts.samples_lost += 1
            return False
        self._last_tx_s = max(t + d, self._last_tx_s)
        self._at_controller_s = self._last_tx_s
        self._sample_k = k
        return True

    def answer(self, command: object) -> None:
        """The controller's answer to the sample that just reached it."""
        if self._at_controller_s is None:
            raise RuntimeError("answer() without a sample that reached the controller")
        sent_s, self._at_controller_s = self._at_controller_s, None
        d = self._one_way_s(self._rx)
        if d is None:
            self.counts.answers_lost += 1
            return
        self._last_rx_s = max(sent_s + d, self._last_rx_s)
        self._arriving.append((self._last_rx_s, self._sample_k, command))

    def acting(self, k: int, held: object) -> object:
        """The command acting over step k: the newest arrived by its end, else ``held``."""
        deadline = (k + 1) * self.dt_s + 1e-12  # float slack: an answer at exactly the deadline is in time
        q = self._arriving
        cmd = held
        newest: int | None = None
        while q and q[0][0] <= deadline:
            _, newest, cmd = q.popleft()
        if newest is not None:
            self._acting_k = newest
        elif self._acting_k is None:
            return held
        age = k - self._acting_k
        self.counts.ages[age] = self.counts.ages.get(age, 0) + 1
        return cmd
