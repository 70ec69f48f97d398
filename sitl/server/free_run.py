"""``python -m sitl serve --no-lockstep``: the plant on the wall clock, optionally over an impaired link.

One physics step per 1/rate/speed of wall time whatever the controller
does: the step's HIL_SENSOR goes out, then whatever arrives until the step's
deadline is taken and the last HIL_ACTUATOR_CONTROLS acts over the step;
with none the previous command is held (motors off until the first), so an
answer that arrives after the deadline (jitter) acts one step late, and one
superseded before the next deadline never acts. A stall of more than 0.1 s of wall time (the
machine lost the CPU) re-anchors the schedule instead of racing to catch up.

With impairments (sitl/server/lossy_link.py) outgoing datagrams go through
``server.tx`` and incoming ones through ``server.rx``: the loop also wakes at
each held datagram's due time to deliver it. During ``--stall-at`` the step's
samples are not sent at all (counted as ``stalled_samples``). Steps over
which no answer to their own sample had arrived (lost, late, or never asked
for) are counted as ``held_commands``; ``max_command_age_us`` is the oldest
sample a command acting over a step answered (after the first command): a
controller starved of the CPU shows here, not as lost datagrams, and the
simulated times at which a command had become 20 ms old are in
``command_gaps`` (at most 1000). ``command_ages`` counts the steps by the age
of the command acting over them, in steps (0: it answered this step's sample).
"""

from __future__ import annotations

import logging
import select
import time
from typing import Any

from sitl.plant.rotors import MOTORS_OFF, Motors
from sitl.server.hil_messages import motors_from
from sitl.server.loop_host import FreeRunHost

log = logging.getLogger(__name__)
_RECV_BYTES = 4096
_MAX_LAG_S = 0.1
_GAP_US = 20_000
_MAX_GAPS = 1000


class _Commands:
    """The last command received (held between arrivals)."""

    def __init__(self) -> None:
        self.motors: Motors = MOTORS_OFF
        self.armed = False
        self.time_usec = -1  # the sample the last command answered


def _take(server: FreeRunHost, inc: Any, addr: tuple[str, int], cmds: _Commands) -> None:
    if addr != server.peer:
        server.new_peer(addr)
    if inc.actuator is not None:
        cmds.motors, cmds.armed, bad = motors_from(inc.actuator)
        cmds.time_usec = inc.actuator.time_usec
        if bad:
            server.stats.non_finite_commands += 1


def _deliver_due(server: FreeRunHost, now: float, cmds: _Commands) -> float | None:
    """Send / take the held datagrams due by ``now``; the next due time, if any."""
    tx, rx = server.tx, server.rx
    nxt = None
    if tx is not None:
        for d in tx.due(now):
            server.sendto(d)
        nxt = tx.next_due()
    if rx is not None:
        for inc, addr in rx.due(now):
            _take(server, inc, addr, cmds)
        r = rx.next_due()
        if r is not None and (nxt is None or r < nxt):
            nxt = r
    return nxt


def free_running(server: FreeRunHost) -> None:
    sim, codec, stats, sock = server.sim, server.codec, server.stats, server.sock
    clock = time.monotonic
    speed = server.cfg.speed
    imp = server.cfg.impairment
    wall_per_step = sim.dt_s / speed if speed > 0.0 else 0.0
    cmds = _Commands()
    sock.setblocking(False)
    rd = (sock,)
    deadline = clock()
    while not server.stop_requested and sim.k < sim.n_steps:
        if imp.stalled(sim.t_s):
            stats.stalled_samples += 1
        else:
            server.send_sample(sim.sample())
        deadline += wall_per_step
        while True:  # take what arrives until this step's wall deadline
            now = clock()
            nxt = _deliver_due(server, now, cmds)
            wake = deadline if nxt is None else min(deadline, nxt)
            # select() waits to the microsecond; a socket timeout is rounded up to whole milliseconds,
            # which at 500 Hz would make the loop fall ever further behind its deadlines.
            # A TCP stream may hold frames already read (sitl/server/plant_socket.py): the kernel has no more.
            if not (sock.pending() or select.select(rd, (), (), max(0.0, wake - now))[0]):
                if clock() >= deadline:
                    break
                continue
            try:
                data, addr = sock.recvfrom(_RECV_BYTES)
            except BlockingIOError:
                continue
            except OSError as exc:
                log.debug("recv failed: %s", exc)
                break
            inc = codec.classify(data)
            if not inc.valid:
                stats.garbage += 1
            elif server.rx is not None:
                server.rx.push((inc, addr), clock())
            else:
                _take(server, inc, addr, cmds)
        now = clock()
        server.heartbeat_if_due(now)
        if now - deadline > _MAX_LAG_S:
            deadline = now
        if cmds.time_usec >= 0:
            key = str(round((sim.time_usec - cmds.time_usec) / sim.us_per_step))
            stats.command_ages[key] = stats.command_ages.get(key, 0) + 1
        if cmds.time_usec != sim.time_usec:
            stats.held_commands += 1  # no answer to this step's sample in time: the previous command acts
            age = sim.time_usec - cmds.time_usec
            if cmds.time_usec >= 0 and age > stats.max_command_age_us:
                stats.max_command_age_us = age
            if cmds.time_usec >= 0 and age == _GAP_US and len(stats.command_gaps) < _MAX_GAPS:
                stats.command_gaps.append(sim.t_s)  # a command 20 ms old acting: the controller went quiet
        server.step_plant(cmds.motors, cmds.armed)
