"""When the daemon does its ground work: after each control step, or from the event loop when no plant steps it.

Ground traffic never stands between an IMU sample and its answer. Once a step's actuator reply is on the
wire (``after_step``) the queued datagrams, the telemetry tick and parameter lists (autopilot/daemon/
ground_pump.py) are served in the gap before the next sample, within ``PUMP_BUDGET_S``, a datagram or list
message at a time, and nothing starts while a sample is waiting, unless the queues have waited
``starve_s``: then ``PUMP_MIN_DATAGRAMS`` a step, so neither side starves the other. Without a plant
stepping the loop (no SITL, or it went quiet for ``SIM_IDLE_S``) the same work runs from the event loop: a
timer for the tick, a callback for the queues.

The tick (every ``TICK_S``): the link watchdogs, the commander's events as STATUSTEXT, a heartbeat right
after any state change, the IMU stream report, scheduled telemetry, the sim link's heartbeat and the log
flushes. A tick late because the daemon itself was not scheduled does not judge the links.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.commander import Commander
from autopilot.daemon.ground_pump import GroundPump
from autopilot.mavlink.command_handler import statustext
from autopilot.mavlink.link import FrameTransport
from autopilot.mavlink.telemetry import Schedule, TelemetryBuilder

log = logging.getLogger(__name__)
M = mavlink
TICK_S = 0.005
FLUSH_S = 1.0
PUMP_BUDGET_S = 0.0005  # ground work per control step (the step is 2 ms at 500 Hz, its answer takes ~0.2 ms)
PUMP_MIN_DATAGRAMS = 2  # per step, sample waiting or not, once the queues have waited starve_s
PUMP_STARVE_S = TICK_S  # the longest ground traffic (or the tick) waits on back-to-back samples
SIM_IDLE_S = 2 * TICK_S  # no control step for this long: the event loop runs the tick and the queues itself
STALL_S = 0.25  # a tick this late means the daemon itself lost the CPU


class GroundLoop:
    """The ground links' work and the tick, scheduled around the control steps.

    ``imu_report(now)`` gives the sim link's once-a-second IMU stream summary (or None); ``flush_logs`` writes
    the logs out; ``yield_cpu`` (sched_yield under a real-time policy, else None) runs first after each step.
    """

    def __init__(self, commander: Commander, pump: GroundPump, telemetry: TelemetryBuilder,
                 schedules: dict[str, Schedule], transports: dict[str, FrameTransport],
                 broadcast: Callable[[Any], None], imu_report: Callable[[float], str | None],
                 flush_logs: Callable[[], None], yield_cpu: Callable[[], None] | None) -> None:
        self.commander = commander
        self.pump = pump
        self.telemetry = telemetry
        self.schedules = schedules
        self.transports = transports
        self._broadcast = broadcast
        self._imu_report = imu_report
        self._flush_logs = flush_logs
        self._yield_cpu = yield_cpu
        self.starve_s = PUMP_STARVE_S
        self.steps_behind = 0  # steps whose sample waited for the end of some ground work
        self._behind = False  # ground work just ended with an IMU sample waiting
        self._scheduled = False
        self._starved_since: float | None = None  # since when the queues have waited on back-to-back samples
        self._last_step = -1e9
        self._last_tick = self._next_tick = time.monotonic()
        self._last_flush = self._last_tick
        self._last_sim_hb = 0.0
        self._last_state = (commander.armed, commander.mode)

    def take_behind(self) -> bool:
        """For the step about to run: did its sample wait for ground work to end? (Counted; cleared.)"""
        behind, self._behind = self._behind, False
        if behind:
            self.steps_behind += 1
        return behind

    def _sim_active(self, now: float) -> bool:
        """A plant is stepping the loop: its steps run the pump (after_step)."""
        return now - self._last_step < SIM_IDLE_S

    def wake(self) -> None:
        """Ground work arrived: serve it soon from the event loop unless a plant's steps will."""
        if not self._sim_active(time.monotonic()):
            self._schedule()

    def _schedule(self) -> None:
        if not self._scheduled:
            self._scheduled = True
            asyncio.get_running_loop().call_soon(self._idle_pump)

    def _idle_pump(self) -> None:
        """No plant stepping: the queues from the event loop, a budget per pass, then the next pass."""
        self._scheduled = False
        if self._sim_active(time.monotonic()):
            return  # the next control step pumps
        if self.pump.serve(time.perf_counter() + PUMP_BUDGET_S) and self.pump.sample_waiting():
            self._behind = True
        if self.pump.pending:
            self._schedule()

    def after_step(self) -> None:
        """Called once a step's actuator reply is on the wire: the ground work of one step.

        Under a real-time policy the CPU first goes to whoever our reply woke: a plant at the same FIFO
        priority queued on our core cannot preempt us and would wait out this ground work. (At normal priority
        the yield also shortened that wait, p99 380 -> 49-144 us in benchmarks/bench_load.py, but it handed the
        core to any busy process each step: a wall-clock ground station on a loaded machine then stalled
        more often, tests/test_gcs_flip.py.) Nothing starts while the next sample is waiting (samples back
        to back: the plant catching up after we lost the CPU), except to make progress once the queues or the
        tick have waited starve_s: then PUMP_MIN_DATAGRAMS and one list message a step until a gap
        serves more."""
        if self._yield_cpu is not None:
            self._yield_cpu()
        self._last_step = now = time.monotonic()
        deadline = time.perf_counter() + PUMP_BUDGET_S
        pump = self.pump
        starved = self._starved_since is not None and now - self._starved_since >= self.starve_s
        forced_in, forced_out = (PUMP_MIN_DATAGRAMS, 1) if starved else (0, 0)
        served_in = pump.serve_inbox(deadline, forced_in)
        ticked = now >= self._next_tick and (now - self._next_tick >= self.starve_s or not pump.sample_waiting())
        if ticked:
            self.tick_once(now)
        served_out = pump.serve_out(deadline, forced_out)
        if not pump.pending or served_in > forced_in or served_out > forced_out:
            self._starved_since = None  # empty, or a gap served more than the minimum
        elif self._starved_since is None:
            self._starved_since = now
        if (served_in or served_out or ticked) and pump.sample_waiting():
            self._behind = True

    async def run(self, stop: asyncio.Event, startup_texts: list[str]) -> None:
        """The tick's timer, for when no plant steps the loop (while one does, after_step runs the tick)."""
        for text in startup_texts:
            self._broadcast(statustext(M.MAV_SEVERITY_WARNING, text))
        self._last_tick = self._next_tick = time.monotonic()
        while not stop.is_set():
            now = time.monotonic()
            if self._sim_active(now):
                await asyncio.sleep(SIM_IDLE_S)  # only to notice the plant going quiet
                continue
            if now >= self._next_tick:
                self.pump.serve_inbox(time.perf_counter() + PUMP_BUDGET_S)  # what came first, before the watchdogs
                self.tick_once(now)
                self.pump.serve_out(time.perf_counter() + PUMP_BUDGET_S)
                if self.pump.sample_waiting():
                    self._behind = True
                if self.pump.pending:
                    self._schedule()
            await asyncio.sleep(max(0.0, self._next_tick - time.monotonic()))

    def tick_once(self, now: float) -> None:
        """Watchdogs, events, telemetry, the sim heartbeat and log flushes: every TICK_S."""
        c = self.commander
        self._next_tick = max(self._next_tick + TICK_S, now)  # keep the phase, never a burst after a stall
        if now - self._last_tick > STALL_S:
            # We were not scheduled: the links' silence is ours, not theirs. Let the datagrams that
            # queued up meanwhile be read before any watchdog judges the links.
            log.warning("daemon loop stalled %.0f ms; link watchdogs wait one tick", (now - self._last_tick) * 1e3)
        else:
            c.check_links(now)
        self._last_tick = now
        for ev in c.drain_events():
            self._broadcast(statustext(int(ev.severity), ev.text))
        state = (c.armed, c.mode)
        if state != self._last_state:  # takeoff done, failsafes, auto-disarm: say so now, not within 1 s
            self._last_state = state
            self._broadcast(self.telemetry.heartbeat())
        imu_text = self._imu_report(now)
        if imu_text is not None:
            log.warning("%s", imu_text)
            self._broadcast(statustext(M.MAV_SEVERITY_WARNING, imu_text))
        for name, sched in self.schedules.items():
            tr = self.transports[name]
            for mid in sched.due(now):
                msg = self.telemetry.build(mid, now)
                if msg is not None:
                    tr.send(msg)
        if now - self._last_sim_hb >= 1.0:
            self._last_sim_hb = now
            self.transports["sim"].send(self.telemetry.heartbeat())
        if now - self._last_flush >= FLUSH_S:
            self._last_flush = now
            self._flush_logs()
