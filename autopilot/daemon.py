"""The autopilot daemon: lifecycle, links and the control step, glued to the pure commander/core.

serve -> startup (config, params, links) -> main loop (one control step per
HIL_SENSOR, in the datagram callback, so IMU-in to actuator-out never waits
on the event loop; a telemetry/watchdog tick; a parameter saver) ->
shutdown (motors to zero, logs flushed and closed; latency.json and
links.json written). Signal handlers only set a flag; a second signal
forces exit.

Hostile peers: each datagram is parsed on its own, garbage counted (link.py);
a signing key or system-id allow-list gates state changes (signing.py); bulk
replies (parameter lists) are paced through an outbox so ground stations
cannot hold up an IMU sample; a tick late because the daemon itself was not
scheduled does not judge the links.
"""

from __future__ import annotations

import asyncio
import logging
import signal
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander import Commander
from autopilot.commander_config import altitude_gains, commander_config, controller_config, controller_kind
from autopilot.controller_config import ControllerConfig, build_core
from autopilot.flight_log import FlightLog
from autopilot.gcs_handler import COMPONENT_ID, SYSTEM_ID, GcsHandler, statustext
from autopilot.link import MavLink, UdpTransport, open_udp
from autopilot.link_stats import write_link_stats
from autopilot.param_apply import apply_param_changes
from autopilot.param_defs import PARAM_DEFS
from autopilot.param_service import ParamService
from autopilot.params import ParamRegistry
from autopilot.signing import SigningGate
from autopilot.sim_step import SimStepper
from autopilot.telemetry import Schedule, TelemetryBuilder
from autopilot.vehicle import Vehicle

log = logging.getLogger(__name__)
M = mavlink
TICK_S = 0.005
STATE_COMMANDS = frozenset({M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_CMD_DO_SET_MODE, M.MAV_CMD_NAV_TAKEOFF,
                            M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_LOITER_UNLIM})
FLUSH_S = 1.0
BULK_REPLY = 8  # replies longer than this are paced through the outbox
OUTBOX_MAX = 4096  # a flood of list requests drops the oldest queued replies
STALL_S = 0.25  # a tick this late means the daemon itself lost the CPU
REFUSAL_TEXT_PERIOD_S = 2.0  # at most one STATUSTEXT per this about refused (unsigned...) messages
LINK_IDS = {"gcs": 1, "api": 2}  # MAVLink 2 signing link ids of our outgoing streams


@dataclass(frozen=True)
class DaemonConfig:
    sim_port: int = 4560
    gcs_port: int = 14550
    api_port: int = 14540
    host: str = "127.0.0.1"
    log_dir: Path = Path("logs")
    params_file: Path | None = None
    controller: ControllerConfig = ControllerConfig()
    vehicle: Vehicle = Vehicle()
    signing_key: bytes | None = None  # MAVLink 2 signing on the GCS and API links (autopilot/signing.py)
    gcs_sysids: frozenset[int] | None = None  # only these system ids may change state (None = any)


class Daemon:
    def __init__(self, cfg: DaemonConfig) -> None:
        self.cfg = cfg
        self.stop = asyncio.Event()
        self.params = ParamRegistry(PARAM_DEFS)
        cfg.log_dir.mkdir(parents=True, exist_ok=True)
        self.params_path = cfg.params_file or cfg.log_dir / "params.yaml"
        warnings = self.params.load(self.params_path)
        for warning in warnings:
            log.warning("params: %s", warning)
        # Said once on the links at start-up as well (whoever listens then), not only in the log.
        self._startup_texts = (["Params file corrupt: moved aside, defaults used"] if any(
            "corrupt" in w for w in warnings) else [f"Params: {len(warnings)} load warning(s), see log"] if warnings
            else [])
        self.params.take_changes()
        rate = cfg.controller.rate_hz
        core = build_core(controller_kind(self.params), cfg.vehicle, controller_config(self.params, cfg.controller),
                          altitude_gains(self.params))
        self.commander = Commander(core, commander_config(self.params, cfg.vehicle, rate))
        self._applied_version = self.params.version
        self.boot = time.monotonic()
        self.telemetry = TelemetryBuilder(self.commander, self.boot, self._comm_counts)
        self.handler = GcsHandler(self.commander, ParamService(self.params, SYSTEM_ID, COMPONENT_ID),
                                  self.telemetry, self._params_changed)
        self._save_wanted = asyncio.Event()
        self.flight_log = FlightLog(cfg.log_dir / "flight_record.csv")
        self.links: dict[str, MavLink] = {
            name: MavLink(name, SYSTEM_ID, COMPONENT_ID, cfg.log_dir / f"{name}.tlog") for name in ("sim", "gcs", "api")}
        if cfg.signing_key is not None:
            for name, link_id in LINK_IDS.items():
                self.links[name].enable_signing(cfg.signing_key, link_id)
        self.gate = SigningGate(cfg.signing_key is not None, cfg.gcs_sysids)
        if self.gate.active:
            log.info("GCS/API links: signing %s, system ids %s", "on" if self.gate.signed else "off",
                     sorted(cfg.gcs_sysids) if cfg.gcs_sysids else "any")
        self._last_refusal_text = -1e9
        self._outbox: deque[Any] = deque(maxlen=OUTBOX_MAX)
        self._outbox_dropped = 0
        self.schedules = {"gcs": Schedule(), "api": Schedule()}
        self.transports: dict[str, UdpTransport] = {}
        self.stepper: SimStepper | None = None

    # -- glue callbacks -----------------------------------------------------------
    def _comm_counts(self) -> tuple[int, int]:
        rejected = (sum(link.rejected for link in self.links.values()) + self.handler.counters.setpoints_rejected
                    + self.gate.refused_total)
        # Received counts the ground links only: the 500 Hz IMU stream would dilute drop_rate_comm.
        return rejected, self.links["gcs"].received + self.links["api"].received

    def _params_changed(self) -> None:
        self._save_wanted.set()

    def apply_params_if_changed(self) -> None:
        """At a control-step boundary: rebuild typed configs when the registry moved."""
        if self.params.version == self._applied_version:
            return
        self._applied_version = self.params.version
        apply_param_changes(self.params, self.commander, self.cfg.controller, self.cfg.vehicle)

    def broadcast(self, msg: Any) -> None:
        for name in ("gcs", "api"):
            tr = self.transports.get(name)
            if tr is not None:
                tr.send(msg)

    def _on_gcs_datagram(self, name: str, data: bytes, addr: tuple[str, int]) -> None:
        link = self.links[name]
        tr = self.transports[name]
        for msg in link.parse(data):
            if self.gate.active and not self._admit(name, msg):
                continue
            replies = self.handler.handle(msg, self.schedules[name])
            state_changed = False
            bulk = len(replies) > BULK_REPLY
            for reply, to in replies:
                if reply.get_type() == "COMMAND_ACK" or to is not None:
                    tr.send(reply, to or addr)
                    state_changed |= (reply.get_type() == "COMMAND_ACK" and reply.result == M.MAV_RESULT_ACCEPTED
                                      and reply.command in STATE_COMMANDS)
                elif bulk:
                    self._queue(reply)
                else:
                    self.broadcast(reply)
            if state_changed:
                # Tools read mode and armed state from the heartbeat; waiting up to a
                # second for the next one makes MAVSDK drop offboard and scripts lag.
                self.broadcast(self.telemetry.heartbeat())

    def _queue(self, msg: Any) -> None:
        """A bulk reply (a parameter list: ~90 messages to every peer) goes out one message per event-loop
        pass, so an IMU sample arriving meanwhile waits for one send, not for all of them."""
        if len(self._outbox) == OUTBOX_MAX:
            self._outbox_dropped += 1
        self._outbox.append(msg)
        if len(self._outbox) == 1:
            asyncio.get_running_loop().call_soon(self._drain_outbox)

    def _drain_outbox(self) -> None:
        if self._outbox:
            self.broadcast(self._outbox.popleft())
        if self._outbox:
            asyncio.get_running_loop().call_soon(self._drain_outbox)

    def _admit(self, name: str, msg: Any) -> bool:
        why = self.gate.check(msg)
        if not why or why == "ignore":
            return not why
        now = time.monotonic()
        if now - self._last_refusal_text >= REFUSAL_TEXT_PERIOD_S:
            self._last_refusal_text = now
            text = f"Refused {msg.get_type()} from {msg.get_srcSystem()}: {why}"
            log.warning("%s link: %s (%d refused so far: %s)", name, text, self.gate.refused_total,
                        dict(self.gate.refused))
            self.broadcast(statustext(M.MAV_SEVERITY_WARNING, text))
        return False

    # -- tasks ------------------------------------------------------------------
    async def _tick(self) -> None:
        last_flush = time.monotonic()
        last_sim_hb = 0.0
        last_tick = time.monotonic()
        last_state = (self.commander.armed, self.commander.mode)
        for text in self._startup_texts:
            self.broadcast(statustext(M.MAV_SEVERITY_WARNING, text))
        while not self.stop.is_set():
            now = time.monotonic()
            if now - last_tick > STALL_S:
                # We were not scheduled: the links' silence is ours, not theirs. Let the datagrams that
                # queued up meanwhile be read before any watchdog judges the links.
                log.warning("daemon loop stalled %.0f ms; link watchdogs wait one tick", (now - last_tick) * 1e3)
            else:
                self.commander.check_links(now)
            last_tick = now
            for ev in self.commander.drain_events():
                self.broadcast(statustext(int(ev.severity), ev.text))
            state = (self.commander.armed, self.commander.mode)
            if state != last_state:  # takeoff done, failsafes, auto-disarm: say so now, not within 1 s
                last_state = state
                self.broadcast(self.telemetry.heartbeat())
            imu_text = self.stepper.imu_watch.report(now) if self.stepper is not None else None
            if imu_text is not None:
                log.warning("%s", imu_text)
                self.broadcast(statustext(M.MAV_SEVERITY_WARNING, imu_text))
            for name, sched in self.schedules.items():
                tr = self.transports[name]
                for mid in sched.due(now):
                    msg = self.telemetry.build(mid, now)
                    if msg is not None:
                        tr.send(msg)
            if now - last_sim_hb >= 1.0:
                last_sim_hb = now
                self.transports["sim"].send(self.telemetry.heartbeat())
            if now - last_flush >= FLUSH_S:
                last_flush = now
                self.flush_logs()
            try:
                await asyncio.wait_for(self.stop.wait(), TICK_S)
            except TimeoutError:
                pass

    async def _param_saver(self) -> None:
        while not self.stop.is_set():
            waiter = asyncio.ensure_future(self._save_wanted.wait())
            stopper = asyncio.ensure_future(self.stop.wait())
            await asyncio.wait({waiter, stopper}, return_when=asyncio.FIRST_COMPLETED)
            waiter.cancel()
            stopper.cancel()
            if self._save_wanted.is_set():
                await asyncio.sleep(0.2)  # debounce a burst of PARAM_SETs into one write
                self._save_wanted.clear()
                try:
                    await asyncio.to_thread(self.params.save, self.params_path)
                except OSError as exc:
                    log.error("could not save parameters to %s: %s", self.params_path, exc)

    def flush_logs(self) -> None:
        for link in self.links.values():
            link.flush()
        self.flight_log.flush()

    # -- lifecycle --------------------------------------------------------------
    async def serve(self) -> int:
        loop = asyncio.get_running_loop()
        signals = 0

        def on_signal() -> None:
            nonlocal signals
            signals += 1
            if signals > 1:
                raise SystemExit(1)  # second signal: give up on a graceful stop
            self.stop.set()

        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, on_signal)
        host = self.cfg.host
        self.stepper = SimStepper(self, self.commander, self.links["sim"], self.flight_log)
        self.transports["sim"] = await open_udp(self.links["sim"], (host, 0), (host, self.cfg.sim_port),
                                                self.stepper.on_datagram)
        self.stepper.transport = self.transports["sim"]
        for name, port in (("gcs", self.cfg.gcs_port), ("api", self.cfg.api_port)):
            self.transports[name] = await open_udp(self.links[name], (host, 0), (host, port),
                                                   lambda d, a, n=name: self._on_gcs_datagram(n, d, a))
        local = {n: t.transport.get_extra_info("sockname")[1] for n, t in self.transports.items() if t.transport}
        log.info("autopilot up: sim -> %s:%d, gcs -> %d, api -> %d; local ports sim %d gcs %d api %d", host,
                 self.cfg.sim_port, self.cfg.gcs_port, self.cfg.api_port, local["sim"], local["gcs"], local["api"])
        try:
            async with asyncio.TaskGroup() as tg:
                tg.create_task(self._tick())
                tg.create_task(self._param_saver())
        finally:
            self.shutdown()
        return 0

    def shutdown(self) -> None:
        if self.stepper is not None:
            self.stepper.motors_off()
        for tr in self.transports.values():
            if tr.transport is not None:
                tr.transport.close()
        if self._save_wanted.is_set():
            try:
                self.params.save(self.params_path)
            except OSError as exc:
                log.error("could not save parameters: %s", exc)
        if self.stepper is not None:
            self.stepper.write_stats(self.cfg.log_dir / "latency.json")
        write_link_stats(self, self.cfg.log_dir / "links.json")
        self.flush_logs()
        for link in self.links.values():
            link.close()
        self.flight_log.close()
        log.info("autopilot stopped; logs in %s", self.cfg.log_dir)

