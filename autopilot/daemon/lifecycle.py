"""The autopilot daemon: start-up, the three links, serve, shutdown; the parts wired together, nothing more.

serve -> startup (config, params, links) -> main loop (one control step per
HIL_SENSOR, in the datagram callback, so IMU-in to actuator-out never waits
on the event loop: autopilot/daemon/sim_link.py; the ground work after each
step or from the event loop: autopilot/daemon/ground_loop.py; a parameter
saver) -> shutdown (motors to zero, logs flushed and closed; latency.json and
links.json written). Signal handlers only set a flag; a second signal forces
exit (status 128 + the signal, as a shell reports it).

Hostile peers: each datagram is parsed on its own, garbage counted
(autopilot/mavlink/link.py); a signing key or system-id allow-list gates
state changes (autopilot/mavlink/signing.py, applied in ground_dispatch.py,
which also routes the replies).
"""

from __future__ import annotations

import asyncio
import functools
import logging
import os
import signal
import time
from typing import Any

from autopilot.commander.commander import Commander
from autopilot.core.flight_core import CoreOutput
from autopilot.daemon.config import DaemonConfig
from autopilot.daemon.flight_log import FlightLog
from autopilot.daemon.ground_dispatch import GroundDispatch
from autopilot.daemon.ground_loop import GroundLoop
from autopilot.daemon.ground_pump import GroundPump
from autopilot.daemon.link_stats import link_stats, write_link_stats
from autopilot.daemon.sim_link import Rotors, SampleWaiting, SimStepper
from autopilot.daemon.ulog_recorder import UlogRecorder
from autopilot.mavlink.codec import HilSensor
from autopilot.mavlink.command_handler import COMPONENT_ID, SYSTEM_ID, GcsHandler
from autopilot.mavlink.link import FrameTransport, MavLink, open_udp
from autopilot.mavlink.param_protocol import ParamService
from autopilot.mavlink.sensor_telemetry import SensorTelemetry, battery_from_plant
from autopilot.mavlink.signing import SigningGate
from autopilot.mavlink.tcp_link import TcpClientLink
from autopilot.mavlink.telemetry import Schedule, TelemetryBuilder
from autopilot.params import store
from autopilot.params.bind import apply_param_changes, build_flight_core, commander_config
from autopilot.params.defs import PARAM_DEFS
from autopilot.params.registry import ParamRegistry
from autopilot.params.saver import save_when_changed
from autopilot.params.vehicle_defaults import vehicle_defaults

log = logging.getLogger(__name__)
LINK_IDS = {"gcs": 1, "api": 2}  # MAVLink 2 signing link ids of our outgoing streams


def _realtime() -> bool:
    """This process runs under SCHED_FIFO or SCHED_RR (--rt-priority, autopilot/realtime.py)."""
    try:
        return os.sched_getscheduler(0) in (os.SCHED_FIFO, os.SCHED_RR)
    except (AttributeError, OSError):  # not on this OS
        return False


def _bind_host(remote_host: str) -> str:
    """The UDP sim socket's local address: loopback for a loopback simulator (PX4's default), else any."""
    return remote_host if remote_host.startswith("127.") or remote_host == "localhost" else "0.0.0.0"


class Daemon:
    def __init__(self, cfg: DaemonConfig) -> None:
        self.cfg = cfg
        self.stop = asyncio.Event()
        self.params = ParamRegistry(PARAM_DEFS)
        for refused in self.params.rebase_defaults(vehicle_defaults(cfg.vehicle)):
            log.warning("params: %s", refused)
        cfg.log_dir.mkdir(parents=True, exist_ok=True)
        self.params_path = cfg.params_file or cfg.log_dir / "params.yaml"
        warnings = store.load(self.params, self.params_path)
        for warning in warnings:
            log.warning("params: %s", warning)
        # Said once on the links at start-up as well (whoever listens then), not only in the log.
        self._startup_texts = (["Params file corrupt: moved aside, defaults used"] if any(
            "corrupt" in w for w in warnings) else [f"Params: {len(warnings)} load warning(s), see log"] if warnings
            else [])
        self.params.take_changes()
        core = build_flight_core(self.params, cfg.controller, cfg.vehicle)
        self.commander = Commander(core, commander_config(self.params, cfg.vehicle, cfg.controller.rate_hz))
        self._applied_version = self.params.version
        self.sensors = SensorTelemetry()
        self.telemetry = TelemetryBuilder(self.commander, time.monotonic(), self.comm_counts, self.sensors)
        self.handler = GcsHandler(self.commander, ParamService(self.params, SYSTEM_ID, COMPONENT_ID),
                                  self.telemetry, self._params_changed)
        self._save_wanted = asyncio.Event()
        self.flight_log = FlightLog(cfg.log_dir / "flight_record.csv")
        self.ulog = UlogRecorder(cfg.log_dir, self.params, self.commander)
        self.links: dict[str, MavLink] = {
            name: MavLink(name, SYSTEM_ID, COMPONENT_ID, cfg.log_dir / f"{name}.tlog")
            for name in ("sim", "gcs", "api")}
        if cfg.signing_key is not None:
            for name, link_id in LINK_IDS.items():
                self.links[name].enable_signing(cfg.signing_key, link_id)
        self.gate = SigningGate(cfg.signing_key is not None, cfg.gcs_sysids)
        if self.gate.active:
            log.info("GCS/API links: signing %s, system ids %s", "on" if self.gate.signed else "off",
                     sorted(cfg.gcs_sysids) if cfg.gcs_sysids else "any")
        self.sample_waiting = SampleWaiting()
        self.pump = GroundPump(self._dispatch_datagram, self._send_to, self.sample_waiting, self._handler_error)
        self.schedules = {"gcs": Schedule(), "api": Schedule()}
        self.transports: dict[str, FrameTransport] = {}
        # sched_yield after each step only under a real-time policy (autopilot/daemon/ground_loop.py after_step)
        self.ground = GroundLoop(self.commander, self.pump, self.telemetry, self.schedules, self.transports,
                                 self.broadcast, self._imu_report, self.flush_logs,
                                 os.sched_yield if _realtime() else None)
        self.dispatch = GroundDispatch(self.links, self.transports, self.gate, self.handler, self.schedules, self.pump,
                                       self.telemetry.heartbeat, self.broadcast, self.ground.wake)
        self.stepper = SimStepper(self.commander, self.links["sim"], self.flight_log, self.apply_params_if_changed,
                                  self.ground.after_step, self.ground.take_behind, signing_key=cfg.signing_key,
                                  on_stepped=self._stepped, on_message=self._sim_message)
        self.sim_tcp: TcpClientLink | None = None

    # -- glue -------------------------------------------------------------------
    def comm_counts(self) -> tuple[int, int]:
        """SYS_STATUS errors_comm (frames, setpoints and state changes refused) and the ground frames received."""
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

    def _stepped(self, hs: HilSensor, out: CoreOutput, motors: Rotors, rotors: Rotors | None) -> None:
        """After a step's answer went out: the vibration metric and the ULog."""
        self.sensors.on_sample(hs.time_usec, hs.gyro, hs.acc, rotors)
        self.ulog.record_step(hs, out, motors)

    def _sim_message(self, msg: Any) -> None:
        """The plant's other messages: its battery, if it models one."""
        if msg.get_type() != "BATTERY_STATUS":
            return
        report = battery_from_plant(msg, self.sensors.time_usec)
        if report is None:
            self.links["sim"].reject("BATTERY_STATUS out of range")
            return
        self.sensors.battery = report
        self.ulog.battery(report)

    def broadcast(self, msg: Any) -> None:
        if msg.get_type() == "STATUSTEXT":  # every text said goes into the ULog too
            text = msg.text
            self.ulog.message(int(msg.severity), text.decode("ascii", "replace") if isinstance(text, bytes)
                              else str(text))
        for name in ("gcs", "api"):
            tr = self.transports.get(name)
            if tr is not None:
                tr.send(msg)

    def on_ground_datagram(self, name: str, data: bytes, addr: tuple[str, int]) -> None:
        """datagram_received of the GCS and API links: queue the bytes, nothing more (daemon/ground_loop.py)."""
        if not self.pump.offer(name, data, addr):
            self.links[name].reject("input queue full")
            return
        self.ground.wake()

    def _dispatch_datagram(self, name: str, data: bytes, addr: tuple[str, int]) -> None:
        self.dispatch.on_datagram(name, data, addr)  # the pump is built before the dispatch it serves

    def _handler_error(self, name: str) -> None:
        self.links[name].reject("handler error")

    def _send_to(self, name: str, to: tuple[str, int] | None, msg: Any) -> None:
        self.transports[name].send(msg, to)

    def _imu_report(self, now: float) -> str | None:
        return self.stepper.imu_watch.report(now)

    def _sim_connected(self, fileno: int) -> None:
        """A (re)made TCP connection to the simulator: watch its socket for waiting samples."""
        tcp = self.sim_tcp
        self.sample_waiting.attach(fileno, (lambda: tcp.frames_waiting > 0) if tcp is not None else None)
        # Say who we are at once: a simulator that waits for a first message (ours does) need not wait 1 s.
        self.transports["sim"].send(self.telemetry.heartbeat())

    def flush_logs(self) -> None:
        for link in self.links.values():
            link.flush()
        self.flight_log.flush()
        self.ulog.flush()

    # -- lifecycle --------------------------------------------------------------
    async def serve(self) -> int:
        loop = asyncio.get_running_loop()
        signals = 0

        def on_signal(sig: int) -> None:
            nonlocal signals
            signals += 1
            if signals > 1:
                raise SystemExit(128 + sig)  # second signal: give up on a graceful stop
            self.stop.set()

        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, on_signal, int(sig))
        host, cfg = self.cfg.host, self.cfg
        sim_remote = (cfg.sim_host, cfg.sim_port)
        if cfg.sim_transport == "tcp":
            self.sim_tcp = TcpClientLink(self.links["sim"], sim_remote, self.stepper.on_datagram, self._sim_connected)
            self.transports["sim"] = self.sim_tcp
        else:
            self.transports["sim"] = udp = await open_udp(self.links["sim"], (_bind_host(cfg.sim_host), 0),
                                                          sim_remote, self.stepper.on_datagram)
            self.sample_waiting.attach(udp.socket_fileno())
        self.stepper.transport = self.transports["sim"]
        for name, port in (("gcs", cfg.gcs_port), ("api", cfg.api_port)):
            self.transports[name] = await open_udp(self.links[name], (host, 0), (host, port),
                                                   functools.partial(self.on_ground_datagram, name))
        local = {n: t.local_port() for n, t in self.transports.items()}
        log.info("autopilot up: sim -> %s %s:%d, gcs -> %d, api -> %d; local ports sim %d gcs %d api %d",
                 cfg.sim_transport, cfg.sim_host, cfg.sim_port, cfg.gcs_port, cfg.api_port, local["sim"],
                 local["gcs"], local["api"])
        try:
            async with asyncio.TaskGroup() as tg:
                tg.create_task(self.ground.run(self.stop, self._startup_texts))
                tg.create_task(save_when_changed(self.params, self.params_path, self._save_wanted, self.stop))
                if self.sim_tcp is not None:
                    tg.create_task(self.sim_tcp.run(self.stop))
        finally:
            self.shutdown()
        return 0

    def shutdown(self) -> None:
        self.stepper.motors_off()
        for tr in self.transports.values():
            tr.close()
        if self._save_wanted.is_set():
            try:
                store.save(self.params.non_default(), self.params_path)
            except OSError as exc:
                log.error("could not save parameters: %s", exc)
        log_dir = self.cfg.log_dir
        self.stepper.write_stats(log_dir / "latency.json", log_dir / "step_timing.csv")
        stats = link_stats(self.links, self.handler.counters, self.gate, self.pump, self.ground.steps_behind,
                           self.stepper, self.sim_tcp)
        write_link_stats(stats, self.gate.active, log_dir / "links.json")
        self.flush_logs()
        for link in self.links.values():
            link.close()
        self.flight_log.close()
        self.ulog.close()
        log.info("autopilot stopped; logs in %s", log_dir)
