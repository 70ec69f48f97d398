"""Command line of the autopilot daemon: flags validated, configs loaded, then Daemon.serve()."""

from __future__ import annotations

import argparse
import asyncio
import ipaddress
import logging
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from autopilot.config.schema import ConfigError
from autopilot.daemon.config import DaemonConfig
from autopilot.daemon.lifecycle import Daemon
from autopilot.mavlink.signing import SigningKeyError, load_key
from autopilot.params.controller import load_controller_config
from autopilot.params.vehicle_file import load_vehicle
from autopilot.realtime import apply_rt_priority, rt_priority

REPO = Path(__file__).resolve().parents[2]


def port(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 1 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"port must be 1..65535: {text!r}")
    return v


@dataclass(frozen=True)
class SimAddress:
    """``--sim udp:HOST:PORT`` (we send to a plant there, today's link) or ``tcp:HOST:PORT`` (we connect to a
    simulator listening there, as PX4 does)."""

    transport: Literal["udp", "tcp"]
    host: str
    port: int


def sim_address(text: str) -> SimAddress:
    kind, sep, rest = text.partition(":")
    host, sep2, port_text = rest.rpartition(":")
    if not sep or not sep2 or kind not in ("udp", "tcp"):
        raise argparse.ArgumentTypeError(f"expected udp:HOST:PORT or tcp:HOST:PORT, got {text!r}")
    if host == "localhost":
        host = "127.0.0.1"
    try:
        ipaddress.IPv4Address(host)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an IPv4 address: {host!r} in {text!r}") from None
    return SimAddress("udp" if kind == "udp" else "tcp", host, port(port_text))


def sysid_list(text: str) -> frozenset[int]:
    try:
        ids = frozenset(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of system ids: {text!r}") from None
    if not ids or not all(1 <= i <= 255 for i in ids):
        raise argparse.ArgumentTypeError(f"system ids must be 1..255: {text!r}")
    return ids


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m autopilot",
                                description="ADRC acrobatic autopilot daemon (MAVLink over UDP; the sim link also TCP)")
    sim = p.add_mutually_exclusive_group()
    sim.add_argument("--sim-port", type=port, default=None,
                     help="SITL plant UDP port on 127.0.0.1 (default 4560); the same as --sim udp:127.0.0.1:PORT")
    sim.add_argument("--sim", type=sim_address, default=None, metavar="{udp,tcp}:HOST:PORT",
                     help="the simulator link: udp (our SITL's default) or tcp, as PX4 connects to Gazebo "
                          "Classic, jMAVSim, AirSim or RotorPy listening on TCP 4560 (retried until it is up)")
    p.add_argument("--gcs-port", type=port, default=14550, help="ground station port (default 14550)")
    p.add_argument("--api-port", type=port, default=14540, help="offboard API port, MAVSDK (default 14540)")
    p.add_argument("--config", type=Path, default=REPO / "config" / "controller.yaml", help="controller YAML")
    p.add_argument("--vehicle", type=Path, default=REPO / "config" / "vehicle.yaml",
                   help="the controller's vehicle model YAML")
    p.add_argument("--log-dir", type=Path, default=Path("logs"), help="tlogs, flight record, params (default ./logs)")
    p.add_argument("--params", type=Path, default=None, help="parameter file (default <log-dir>/params.yaml)")
    p.add_argument("--signing-key", type=Path, default=None, metavar="FILE",
                   help="MAVLink 2 signing key (32 raw bytes or 64 hex digits, mode 0600): GCS/API state changes "
                        "must be signed, everything sent is signed")
    p.add_argument("--gcs-sysids", type=sysid_list, default=None, metavar="ID,...",
                   help="only these ground-station system ids may change state (e.g. 255,254; default any)")
    p.add_argument("--rt-priority", type=rt_priority, default=None, metavar="N",
                   help="run under SCHED_FIFO at priority N (1..99; needs root or CAP_SYS_NICE, "
                        "else a warning and normal priority)")
    p.add_argument("-v", "--verbose", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    sim = args.sim or SimAddress("udp", "127.0.0.1", args.sim_port or 4560)
    try:
        key = load_key(args.signing_key) if args.signing_key is not None else None
        cfg = DaemonConfig(sim_port=sim.port, sim_transport=sim.transport, sim_host=sim.host,
                           gcs_port=args.gcs_port, api_port=args.api_port,
                           log_dir=args.log_dir, params_file=args.params,
                           controller=load_controller_config(args.config), vehicle=load_vehicle(args.vehicle),
                           signing_key=key, gcs_sysids=args.gcs_sysids)
    except (ConfigError, SigningKeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    apply_rt_priority(args.rt_priority, logging.getLogger(__name__))
    try:
        return asyncio.run(_serve(cfg))
    except KeyboardInterrupt:
        return 130


async def _serve(cfg: DaemonConfig) -> int:
    try:
        daemon = Daemon(cfg)
    except OSError as exc:
        logging.getLogger(__name__).error("cannot start: %s", exc)
        return 2
    return await daemon.serve()
