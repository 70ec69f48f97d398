"""The autopilot daemon: lifecycle, links and the control step, glued to the pure commander/core.

serve -> startup (config, params, links) -> main loop (one control step per
HIL_SENSOR, in the datagram callback, so IMU-in to actuator-out never waits
on the event loop; a telemetry/watchdog tick; a parameter saver) ->
shutdown (motors to zero, logs flushed and closed). Signal handlers only set
a flag; a second signal forces exit.
"""

from __future__ import annotations

import asyncio
import logging
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander import Commander
from autopilot.commander_config import (altitude_gains, commander_config, controller_config, controller_kind,
                                        retune_core)
from autopilot.controller_config import ControllerConfig, build_core
from autopilot.flight_log import FlightLog
from autopilot.gcs_handler import COMPONENT_ID, SYSTEM_ID, GcsHandler, statustext
from autopilot.link import MavLink, UdpTransport, open_udp
from autopilot.param_defs import PARAM_DEFS
from autopilot.param_service import ParamService
from autopilot.params import ParamRegistry
from autopilot.sim_step import SimStepper
from autopilot.telemetry import Schedule, TelemetryBuilder
from autopilot.vehicle import Vehicle

log = logging.getLogger(__name__)
M = mavlink
TICK_S = 0.005
STATE_COMMANDS = frozenset({M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_CMD_DO_SET_MODE, M.MAV_CMD_NAV_TAKEOFF,
                            M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_LOITER_UNLIM})
FLUSH_S = 1.0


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


class Daemon:
    def __init__(self, cfg: DaemonConfig) -> None:
        self.cfg = cfg
        self.stop = asyncio.Event()
        self.params = ParamRegistry(PARAM_DEFS)
        cfg.log_dir.mkdir(parents=True, exist_ok=True)
        self.params_path = cfg.params_file or cfg.log_dir / "params.yaml"
        for warning in self.params.load(self.params_path):
            log.warning("params: %s", warning)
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
        self.schedules = {"gcs": Schedule(), "api": Schedule()}
        self.transports: dict[str, UdpTransport] = {}
        self.stepper: SimStepper | None = None

    # -- glue callbacks -----------------------------------------------------------
    def _comm_counts(self) -> tuple[int, int]:
        rejected = sum(link.rejected for link in self.links.values()) + self.handler.counters.setpoints_rejected
        return rejected, sum(link.received for link in self.links.values())

    def _params_changed(self) -> None:
        self._save_wanted.set()

    def apply_params_if_changed(self) -> None:
        """At a control-step boundary: rebuild typed configs when the registry moved."""
        if self.params.version == self._applied_version:
            return
        self._applied_version = self.params.version
        changed = self.params.take_changes()
        cfg = self.cfg
        cc = controller_config(self.params, cfg.controller)
        kind = controller_kind(self.params)
        c = self.commander
        if not retune_core(c.core, cc, altitude_gains(self.params), kind):
            q, z, vz = c.core.estimator.q, c.core.estimator.z_m, c.core.estimator.vz_m_s
            est = c.core.estimator
            c.core = build_core(kind, cfg.vehicle, cc, altitude_gains(self.params))
            c.core.estimator = est
            c.core.reanchor(reset_controller=True)
            log.info("rate controller switched to %s (q %s, z %.2f, vz %.2f)", kind, q, z, vz)
        c.cfg = commander_config(self.params, cfg.vehicle, cfg.controller.rate_hz)
        log.info("parameters applied: %s", ", ".join(changed))

    def broadcast(self, msg: Any) -> None:
        for name in ("gcs", "api"):
            tr = self.transports.get(name)
            if tr is not None:
                tr.send(msg)

    def _on_gcs_datagram(self, name: str, data: bytes, addr: tuple[str, int]) -> None:
        link = self.links[name]
        tr = self.transports[name]
        for msg in link.parse(data):
            replies = self.handler.handle(msg, self.schedules[name])
            state_changed = False
            for reply, to in replies:
                if reply.get_type() == "COMMAND_ACK" or to is not None:
                    tr.send(reply, to or addr)
                    state_changed |= (reply.get_type() == "COMMAND_ACK" and reply.result == M.MAV_RESULT_ACCEPTED
                                      and reply.command in STATE_COMMANDS)
                else:
                    self.broadcast(reply)
            if state_changed:
                # Tools read mode and armed state from the heartbeat; waiting up to a
                # second for the next one makes MAVSDK drop offboard and scripts lag.
                self.broadcast(self.telemetry.heartbeat())

    # -- tasks ------------------------------------------------------------------
    async def _tick(self) -> None:
        last_flush = time.monotonic()
        last_sim_hb = 0.0
        while not self.stop.is_set():
            now = time.monotonic()
            self.commander.check_links(now)
            for ev in self.commander.drain_events():
                self.broadcast(statustext(int(ev.severity), ev.text))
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
        self.flush_logs()
        for link in self.links.values():
            link.close()
        self.flight_log.close()
        log.info("autopilot stopped; logs in %s", self.cfg.log_dir)

