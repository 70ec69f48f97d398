"""``python -m sitl serve``: the quadrotor plant as a MAVLink peer over UDP (PX4 simulator API).

Lifecycle: load the scenario -> bind 127.0.0.1:port and print
``SITL listening on 127.0.0.1:<port>`` (the only stdout line) -> wait for the
first well-formed MAVLink datagram, whose sender becomes the peer (the
latest valid sender always is) -> step loop -> flush and close the truth
log. Exit 0 at the end of ``--duration`` simulated seconds or on
SIGINT/SIGTERM (a second signal forces exit 130).

Per step the plant sends HIL_STATE_QUATERNION (ground truth, decimated to
``--truth-hz``) then HIL_SENSOR, and HEARTBEAT at 1 Hz of wall time.

Lockstep (default): exactly one physics step per HIL_ACTUATOR_CONTROLS,
then the next HIL_SENSOR. After 100 ms without one the current HIL_SENSOR
is sent again (new seq, same time_usec, time does not advance), so a
restarted controller picks up. A controller answering both the original and
a resend would double-step the plant, so after k resends of a sample, up to
k further replies carrying that sample's time_usec are dropped as
duplicates. ``--speed F`` > 0 sleeps before each HIL_SENSOR that would run
ahead of F x wall time (a stall > 0.1 s re-anchors instead of racing).

``--no-lockstep``: a wall-clock loop at the step rate / speed that steps
regardless, holding the last command (motors off until the first one), in
sitl/free_run.py; there the link can be impaired on the wall clock (--loss,
--delay-ms, --jitter-ms, --dup, --reorder, --stall-at: sitl/lossy_link.py).

Lockstep with --loss, --delay-ms, --jitter-ms or --stall-at impairs the link
in simulated time instead (sitl/lossy_link.py SimTimeLink), whatever the
machine's load: a lost sample is not sent and the plant steps on with the
command it holds, a lost answer is not applied, an answer that would have
arrived after its step's end acts from the next step on (or never, if a
newer one arrives by then). The fates start at the first armed answer, so a
flight is the same from arming on whenever the ground station arms; a stall
holds samples back at its simulated time. --dup and --reorder are wall-clock
only.

``--stats-json`` writes the counters below and, in lockstep, the round trip
from each HIL_SENSOR sent to the HIL_ACTUATOR_CONTROLS that answers it
(median, p99; the controller's whole latency, queueing included).

Blocking socket with a timeout, not asyncio: for a strict ping-pong it is
several times cheaper per round trip (shared/design/performance-notes.md).
"""

from __future__ import annotations

from collections.abc import Callable

import json
import logging
import signal
import socket
import time
from dataclasses import asdict, dataclass, field
from types import FrameType
from typing import Any

from autopilot.config_schema import ConfigError
from sitl import plant
from sitl.free_run import free_running
from sitl.hil_messages import MOTORS_OFF, HilCodec, Motors, motors_from
from sitl.lossy_link import LossyLink, SimTimeLink
from sitl.sensors import ImuSample
from sitl.served_plant import SimPlant
from sitl.serve_config import HEARTBEAT_PERIOD_S, RESEND_AFTER_S, ServeConfig, check
from sitl.truth_log import TruthLog

log = logging.getLogger(__name__)
_RECV_BYTES = 4096
_MAX_LAG_S = 0.1  # paced runs re-anchor after falling this far behind
_MAX_RTT_SAMPLES = 200_000


@dataclass
class Stats:
    steps: int = 0
    resends: int = 0
    garbage: int = 0
    duplicates_dropped: int = 0
    non_finite_commands: int = 0
    send_errors: int = 0
    stalled_samples: int = 0
    held_commands: int = 0
    max_command_age_us: int = 0
    command_gaps: list[float] = field(default_factory=list)
    command_ages: dict[str, int] = field(default_factory=dict)  # steps since the acting command's sample -> steps


class PlantServer:
    def __init__(self, cfg: ServeConfig) -> None:
        self.cfg = check(cfg)
        self.sim = SimPlant(self.cfg)
        self.codec = HilCodec()
        self.stats = Stats()
        self.stop_requested = False
        self.peer: tuple[str, int] | None = None
        rate = self.sim.rate_hz
        self.truth_every = max(1, round(rate / cfg.truth_hz)) if cfg.truth_hz > 0.0 else 0
        self._next_heartbeat = 0.0
        self.rtt_ns: list[int] = []
        imp = self.cfg.impairment
        hold_s = 1.5 / rate
        wall = imp.active and not self.cfg.lockstep
        self.tx: LossyLink[bytes] | None = LossyLink(imp, 0, hold_s) if wall else None
        self.rx: LossyLink[Any] | None = LossyLink(imp, 1, hold_s) if wall else None
        self.sim_link: SimTimeLink | None = None  # lockstep impairments, from the first armed answer on
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((cfg.host, cfg.port))
        except OSError as exc:
            self.sock.close()
            raise ConfigError(f"--port {cfg.port}: cannot bind {cfg.host}: {exc.strerror or exc}") from None
        self.port = self.sock.getsockname()[1]

    # -- lifecycle -------------------------------------------------------------------------------------------
    def serve(self, announce: Callable[[str], None]) -> int:
        """``announce`` gets the one stdout line tests and scripts read the port from."""
        try:
            truth = TruthLog(self.cfg.truth_log)
        except OSError as exc:
            self.sock.close()
            raise ConfigError(f"--truth-log {self.cfg.truth_log}: {exc.strerror or exc}") from None
        previous = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            announce(f"SITL listening on {self.cfg.host}:{self.port}")
            sim = self.sim
            log.info("serving %s at %g Hz for %d steps, seed %d, %s, speed %g", sim.name, sim.rate_hz,
                     sim.n_steps, sim.seed, "lockstep" if self.cfg.lockstep else "free-running", self.cfg.speed)
            if self._wait_for_peer():
                if self.cfg.lockstep:
                    self._lockstep(truth)
                else:
                    free_running(self, truth)
        finally:
            truth.close()
            self.sock.close()
            for s, h in previous.items():
                signal.signal(s, h)
            self._report()
        return 0

    def _report(self) -> None:
        st = self.stats
        out: dict[str, Any] = asdict(st)
        lat = sorted(self.rtt_ns)
        if lat:
            out.update(rtt_samples=len(lat), rtt_median_us=lat[len(lat) // 2] / 1000.0,
                       rtt_p99_us=lat[int(len(lat) * 0.99)] / 1000.0, rtt_p999_us=lat[int(len(lat) * 0.999)] / 1000.0,
                       rtt_max_us=lat[-1] / 1000.0)
        for name, link in (("tx", self.tx), ("rx", self.rx)):
            if link is not None:
                out[name] = asdict(link.counts)
        if self.sim_link is not None:
            out["sim_link"] = asdict(self.sim_link.counts)
            out["sim_link"]["late_fraction"] = self.sim_link.counts.late_fraction()
        log.info("stopped at t=%.3f s after %d steps (%s); resends %d, garbage %d, duplicates %d, "
                 "non-finite commands %d, send errors %d%s%s", self.sim.t_s, st.steps,
                 "signal" if self.stop_requested else "done", st.resends, st.garbage,
                 st.duplicates_dropped, st.non_finite_commands, st.send_errors,
                 f"; round trip median {out['rtt_median_us']:.0f} us p99 {out['rtt_p99_us']:.0f} us" if lat else "",
                 "".join(f"; {n} {out[n]}" for n in ("tx", "rx", "sim_link") if n in out))
        if self.cfg.stats_json is not None:
            try:
                self.cfg.stats_json.write_text(json.dumps(out))
            except OSError as exc:
                log.error("could not write %s: %s", self.cfg.stats_json, exc)

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if self.stop_requested:
            raise SystemExit(130)
        self.stop_requested = True

    # -- link ------------------------------------------------------------------------------------------------
    def _send(self, data: bytes) -> None:
        if self.tx is not None:
            now = time.monotonic()
            self.tx.push(data, now)
            for d in self.tx.due(now):
                self._sendto(d)
            return
        self._sendto(data)

    def _sendto(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.peer)  # type: ignore[arg-type]
        except OSError as exc:
            self.stats.send_errors += 1
            log.debug("send to %s failed: %s", self.peer, exc)

    def _new_peer(self, addr: tuple[str, int]) -> None:
        was = "" if self.peer is None else f" (was {self.peer[0]}:{self.peer[1]})"
        log.info("peer %s:%d%s", addr[0], addr[1], was)
        self.peer = addr

    def _heartbeat_if_due(self, now: float) -> None:
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + HEARTBEAT_PERIOD_S
            self._send(self.codec.heartbeat())

    def _send_sample(self, imu: ImuSample) -> None:
        sim = self.sim
        if self.truth_every and sim.k % self.truth_every == 0:
            accel = plant.specific_force_body_m_s2(sim.model, sim.state)
            self._send(self.codec.state_quaternion(sim.time_usec, sim.state, accel))
        self._send(self.codec.sensor(sim.time_usec, imu))

    def _wait_for_peer(self) -> bool:
        self.sock.settimeout(RESEND_AFTER_S)
        while not self.stop_requested:
            try:
                data, addr = self.sock.recvfrom(_RECV_BYTES)
            except TimeoutError:
                continue
            except OSError as exc:
                log.debug("recv failed: %s", exc)
                continue
            if self.codec.classify(data).valid:
                self._new_peer(addr)
                self._heartbeat_if_due(time.monotonic())
                return True
            self.stats.garbage += 1
        return False

    # -- loops -----------------------------------------------------------------------------------------------
    def _step(self, truth: TruthLog, motors: Motors, armed: bool) -> None:
        sim = self.sim
        t, state = sim.t_s, sim.state
        truth.row(t, state, sim.advance(motors), armed, sim.last_zeta_nm)
        self.stats.steps += 1

    def _answered(self, motors: Motors, armed: bool) -> tuple[Motors, bool]:
        """Lockstep: the command acting over this step, given the answer to its sample."""
        link = self.sim_link
        if link is None:
            if armed and self.cfg.impairment.active:
                self.sim_link = SimTimeLink(self.cfg.impairment, self.sim.dt_s)
            self._held = (motors, armed)
            return self._held
        link.answer((motors, armed))
        self._held = link.acting(self.sim.k, self._held)  # type: ignore[assignment]
        return self._held

    def _next_sample(self, truth: TruthLog) -> ImuSample | None:
        """Lockstep: the next sample to send, stepping on over those the simulated-time link loses or the
        stall holds back (the plant holds its command); None when the run ends first."""
        sim, imp = self.sim, self.cfg.impairment
        while True:
            imu = sim.sample()
            link = self.sim_link
            if imp.stalled(sim.t_s):
                self.stats.stalled_samples += 1
            elif link is None or link.sample_reaches_controller(sim.k):
                return imu
            if link is not None:
                self._held = link.acting(sim.k, self._held)  # type: ignore[assignment]
            self._step(truth, *self._held)
            if sim.k >= sim.n_steps:
                return None

    def _lockstep(self, truth: TruthLog) -> None:
        sim, codec, stats, sock = self.sim, self.codec, self.stats, self.sock
        recv, classify, clock = sock.recvfrom, codec.classify, time.monotonic
        rtt = self.rtt_ns
        sock.settimeout(RESEND_AFTER_S)
        speed = self.cfg.speed
        wall_per_step = sim.dt_s / speed if speed > 0.0 else 0.0
        n = sim.n_steps
        self._held: tuple[Motors, bool] = (MOTORS_OFF, False)
        impaired = self.cfg.impairment.active
        next_imu = self._next_sample(truth)
        if next_imu is None:
            return
        imu = next_imu
        self._send_sample(imu)
        last_tx = t0_wall = clock()
        resends = dup_budget = 0
        dup_time = -1
        while not self.stop_requested:
            try:
                data, addr = recv(_RECV_BYTES)
            except TimeoutError:
                data = None
            except OSError as exc:
                log.debug("recv failed: %s", exc)
                data = None
            now = clock()
            if now >= self._next_heartbeat:
                self._heartbeat_if_due(now)
            if data is not None:
                inc = classify(data)
                if not inc.valid:
                    stats.garbage += 1
                else:
                    if addr != self.peer:
                        self._new_peer(addr)
                    act = inc.actuator
                    if act is not None:
                        if act.time_usec == dup_time and dup_budget > 0:
                            dup_budget -= 1
                            stats.duplicates_dropped += 1
                            continue
                        if resends == 0 and len(rtt) < _MAX_RTT_SAMPLES:
                            rtt.append(int((now - last_tx) * 1e9))
                        motors, armed, bad = motors_from(act)
                        if bad:
                            stats.non_finite_commands += 1
                        if impaired:
                            motors, armed = self._answered(motors, armed)
                        self._step(truth, motors, armed)
                        if sim.k >= n:
                            return
                        dup_time, dup_budget, resends = round((sim.k - 1) * sim.us_per_step), resends, 0
                        next_imu = self._next_sample(truth) if impaired else sim.sample()
                        if next_imu is None:
                            return
                        imu = next_imu
                        if wall_per_step:
                            ahead = t0_wall + sim.k * wall_per_step - clock()
                            if ahead > 0.0:
                                time.sleep(ahead)
                            elif ahead < -_MAX_LAG_S:
                                t0_wall -= ahead
                        self._send_sample(imu)
                        last_tx = clock()
                        continue
            if now - last_tx >= RESEND_AFTER_S:
                self._send(codec.sensor(sim.time_usec, imu))
                stats.resends += 1
                resends += 1
                last_tx = now


def run(cfg: ServeConfig, announce: Callable[[str], None]) -> int:
    """Serve until the duration elapses or a signal arrives; ConfigError for bad config."""
    return PlantServer(cfg).serve(announce)
