"""``python -m sitl serve``: the quadrotor plant as a MAVLink peer over UDP or TCP (PX4 simulator API).

Lifecycle: load the scenario -> bind 127.0.0.1:port and print
``SITL listening on 127.0.0.1:<port>`` (the only stdout line) -> wait for the
first well-formed MAVLink datagram, whose sender becomes the peer (the
latest valid sender always is) -> step loop -> flush and close the truth
log. Exit 0 at the end of ``--duration`` simulated seconds or on
SIGINT/SIGTERM (a second signal forces exit 128 + the signal, 130 for Ctrl-C).

Per step the plant sends HIL_STATE_QUATERNION (ground truth, decimated to
``--truth-hz``) then HIL_SENSOR, and HEARTBEAT at 1 Hz of wall time. When
the vehicle's ``esc_telemetry`` is enabled, each HIL_SENSOR (resends too)
is preceded by one ESC_STATUS (sitl/plant/esc_telemetry.py: the rotor rpm
as bidirectional DShot reports it, ``delay_s`` old and noisy; voltage and
current 0), so the report is there when the sample triggers the daemon's
step; the truth log then also has the true rotor speeds (o1..o4). Without
it nothing of this is sent or logged. A plant with a battery sends its
BATTERY_STATUS at ``BATTERY_HZ`` of simulated time, before the sample's ESC_STATUS.

Lockstep (default): exactly one physics step per HIL_ACTUATOR_CONTROLS,
then the next HIL_SENSOR, resent after 100 ms without an answer; the loop is
sitl/server/lockstep.py.

``--no-lockstep``: a wall-clock loop at the step rate / speed that steps
regardless, holding the last command (motors off until the first one), in
sitl/server/free_run.py; there the link can be impaired on the wall clock (--loss,
--delay-ms, --jitter-ms, --dup, --reorder, --stall-at: sitl/server/lossy_link.py).

Lockstep with --loss, --delay-ms, --jitter-ms or --stall-at impairs the link
in simulated time instead (sitl/plant/link_fates.py SimTimeLink), whatever the
machine's load: a lost sample is not sent and the plant steps on with the
command it holds, a lost answer is not applied, an answer that would have
arrived after its step's end acts from the next step on (or never, if a
newer one arrives by then). The fates start at the first armed answer, so a
flight is the same from arming on whenever the ground station arms; a stall
holds samples back at its simulated time while the plant flies on with the
command it holds (--stall-after-arming: that time counted from arming, so it
falls in the same phase of a flight every run). --dup and --reorder are
wall-clock only.

``--stats-json`` writes the counters and, in lockstep, the round trip from
each HIL_SENSOR sent to the HIL_ACTUATOR_CONTROLS that answers it
(sitl/server/stats.py); ``--rtt-csv`` lists every such round trip with its
send time on CLOCK_MONOTONIC, so a benchmark can split a run into phases.

This module owns the lifecycle (bind, announce, wait for the peer, run a
loop, report), the socket, the peer, the heartbeat, the truth log and the
plant step the loops share; a loop sees the server only as the protocol it
needs (sitl/server/loop_host.py ``LockstepHost``, ``FreeRunHost``).

Blocking socket with a timeout, not asyncio: for a strict ping-pong it is
several times cheaper per round trip (shared/design/performance-notes.md).
With ``--tcp`` the plant listens on TCP instead and the controller connects,
as PX4 connects to Gazebo Classic, jMAVSim or RotorPy; the stream is
reframed so that the loops see one frame per read
(sitl/server/plant_socket.py).
"""

from __future__ import annotations

import json
import logging
import signal
import time
from collections.abc import Callable
from types import FrameType
from typing import Any

from autopilot.config.schema import ConfigError
from autopilot.realtime import apply_rt_priority
from sitl.plant import dynamics as plant
from sitl.plant.esc_telemetry import EscTelemetry, Rpm4
from sitl.plant.link_fates import SimTimeLink
from sitl.plant.rotors import Motors
from sitl.plant.sensors import ImuSample
from sitl.server.config import HEARTBEAT_PERIOD_S, RESEND_AFTER_S, ServeConfig, check
from sitl.server.free_run import free_running
from sitl.server.hil_messages import HilCodec
from sitl.server.lockstep import lockstep
from sitl.server.lossy_link import LossyLink
from sitl.server.plant_setup import plant_from_config
from sitl.server.plant_socket import PlantSocket, TcpPlantSocket, UdpPlantSocket
from sitl.server.stats import Stats, stats_summary
from sitl.server.truth_log import TruthLog

log = logging.getLogger(__name__)
_RECV_BYTES = 4096
BATTERY_HZ = 10.0  # as often as a battery monitor reports (PX4's BAT1 estimator runs at ~10 Hz)


class PlantServer:
    """The plant behind one socket (UDP, or a TCP listener): its peer, heartbeat, counters and the impaired
    links, if any."""

    def __init__(self, cfg: ServeConfig) -> None:
        self.cfg = check(cfg)
        self.sim = plant_from_config(self.cfg)
        self.codec = HilCodec()
        self.stats = Stats()
        self.stop_requested = False
        self.peer: tuple[str, int] | None = None
        rate = self.sim.rate_hz
        self.truth_every = max(1, round(rate / cfg.truth_hz)) if cfg.truth_hz > 0.0 else 0
        self.next_heartbeat_s = 0.0
        self.rtt_ns: list[int] = []
        self.rtt_tx_s: list[float] = []  # when each measured sample was sent (time.monotonic)
        imp = self.cfg.impairment
        hold_s = 1.5 / rate
        wall = imp.active and not self.cfg.lockstep
        self.tx: LossyLink[bytes] | None = LossyLink(imp, 0, hold_s) if wall else None
        self.rx: LossyLink[Any] | None = LossyLink(imp, 1, hold_s) if wall else None
        self.sim_link: SimTimeLink | None = None  # lockstep impairments, from the first armed answer on
        esc = self.sim.model.vehicle.esc_telemetry
        self.esc = EscTelemetry(esc, self.sim.seed) if esc.enabled else None
        self.esc_rpm: Rpm4 = (0, 0, 0, 0)  # the report sent with the current sample
        self.truth = TruthLog(None)  # the --truth-log file once serve() opened it
        self.battery_every = max(1, round(rate / BATTERY_HZ)) if self.sim.model.pack is not None else 0
        sock: UdpPlantSocket | TcpPlantSocket = TcpPlantSocket() if cfg.tcp else UdpPlantSocket()
        try:
            sock.bind((cfg.host, cfg.port))
        except OSError as exc:
            sock.close()
            raise ConfigError(f"--port {cfg.port}: cannot bind {cfg.host}: {exc.strerror or exc}") from None
        self.port = sock.getsockname()[1]
        self.sock: PlantSocket = sock
        self._sock = sock

    # -- lifecycle -------------------------------------------------------------------------------------------
    def serve(self, announce: Callable[[str], None]) -> int:
        """``announce`` gets the one stdout line tests and scripts read the port from."""
        try:
            self.truth = TruthLog(self.cfg.truth_log, rotor_speeds=self.esc is not None)
        except OSError as exc:
            self.sock.close()
            raise ConfigError(f"--truth-log {self.cfg.truth_log}: {exc.strerror or exc}") from None
        previous = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            announce(f"SITL listening on {self.cfg.host}:{self.port}")
            sim = self.sim
            log.info("serving %s at %g Hz for %d steps, seed %d, %s, speed %g, over %s", sim.name, sim.rate_hz,
                     sim.n_steps, sim.seed, "lockstep" if self.cfg.lockstep else "free-running", self.cfg.speed,
                     "TCP" if self.cfg.tcp else "UDP")
            if self._wait_for_peer():
                if self.cfg.lockstep:
                    lockstep(self)
                else:
                    free_running(self)
        finally:
            self.truth.close()
            self.sock.close()
            for s, h in previous.items():
                signal.signal(s, h)
            self._report()
        return 0

    def _report(self) -> None:
        st = self.stats
        out = stats_summary(st, self.rtt_ns, self.tx, self.rx, self.sim_link)
        log.info("stopped at t=%.3f s after %d steps (%s); resends %d, garbage %d, duplicates %d, "
                 "non-finite commands %d, send errors %d%s%s", self.sim.t_s, st.steps,
                 "signal" if self.stop_requested else "done", st.resends, st.garbage,
                 st.duplicates_dropped, st.non_finite_commands, st.send_errors,
                 f"; round trip median {out['rtt_median_us']:.0f} us p99 {out['rtt_p99_us']:.0f} us"
                 if "rtt_samples" in out else "",
                 "".join(f"; {n} {out[n]}" for n in ("tx", "rx", "sim_link") if n in out))
        if self.cfg.stats_json is not None:
            try:
                self.cfg.stats_json.write_text(json.dumps(out))
            except OSError as exc:
                log.error("could not write %s: %s", self.cfg.stats_json, exc)
        if self.cfg.rtt_csv is not None:
            rows = "".join(f"{t:.6f},{r / 1000.0:.1f}\n" for t, r in zip(self.rtt_tx_s, self.rtt_ns))
            try:
                self.cfg.rtt_csv.write_text("mono_s,rtt_us\n" + rows)
            except OSError as exc:
                log.error("could not write %s: %s", self.cfg.rtt_csv, exc)

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if self.stop_requested:
            raise SystemExit(128 + signum)  # as the daemon: 130 for a second Ctrl-C
        self.stop_requested = True

    # -- link ------------------------------------------------------------------------------------------------
    def send(self, data: bytes) -> None:
        if self.tx is not None:
            now = time.monotonic()
            self.tx.push(data, now)
            for d in self.tx.due(now):
                self.sendto(d)
            return
        self.sendto(data)

    def sendto(self, data: bytes) -> None:
        try:
            self._sock.sendto(data, self.peer)  # type: ignore[arg-type]
        except OSError as exc:
            self.stats.send_errors += 1
            log.debug("send to %s failed: %s", self.peer, exc)

    def new_peer(self, addr: tuple[str, int]) -> None:
        was = "" if self.peer is None else f" (was {self.peer[0]}:{self.peer[1]})"
        log.info("peer %s:%d%s", addr[0], addr[1], was)
        self.peer = addr

    def heartbeat_if_due(self, now: float) -> None:
        if now >= self.next_heartbeat_s:
            self.next_heartbeat_s = now + HEARTBEAT_PERIOD_S
            self.send(self.codec.heartbeat())

    def send_sample(self, imu: ImuSample) -> None:
        sim = self.sim
        if self.truth_every and sim.k % self.truth_every == 0:
            accel = plant.specific_force_body_m_s2(sim.model, sim.state)
            self.send(self.codec.state_quaternion(sim.time_usec, sim.state, accel))
        pack = sim.model.pack
        if pack is not None and sim.k % self.battery_every == 0:
            self.send(self.codec.battery_status(pack, sim.state.charge, sim.state.pack_current_a))
        if self.esc is not None:
            self.esc.record(sim.t_s, sim.state.rotor_speed_rad_s)
            self.esc_rpm = self.esc.report(sim.t_s)
            self.send(self.codec.esc_status(sim.time_usec, self.esc_rpm))
        self.send(self.codec.sensor(sim.time_usec, imu))

    def resend_sample(self, imu: ImuSample) -> None:
        """The current HIL_SENSOR again (new seq, same time_usec), after its ESC_STATUS if there is one."""
        sim = self.sim
        if self.esc is not None:
            self.send(self.codec.esc_status(sim.time_usec, self.esc_rpm))
        self.send(self.codec.sensor(sim.time_usec, imu))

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
                self.new_peer(addr)
                self.heartbeat_if_due(time.monotonic())
                return True
            self.stats.garbage += 1
        return False

    # -- the step both loops take (sitl/server/lockstep.py, sitl/server/free_run.py) ----------------------------
    def step_plant(self, motors: Motors, armed: bool) -> None:
        """One physics step with ``motors`` held, logged to the truth log."""
        sim = self.sim
        t, state = sim.t_s, sim.state
        if self.esc is not None:  # every step, sent or not, so the delayed report has its history
            self.esc.record(t, state.rotor_speed_rad_s)
        self.truth.row(t, state, sim.advance(motors), armed, sim.last_zeta_nm)
        self.stats.steps += 1


def run(cfg: ServeConfig, announce: Callable[[str], None]) -> int:
    """Serve until the duration elapses or a signal arrives; ConfigError for bad config."""
    server = PlantServer(cfg)
    apply_rt_priority(cfg.rt_priority, log)
    return server.serve(announce)
