"""What the daemon is started with (validated by autopilot/daemon/cli.py before it gets here)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from autopilot.core.vehicle import Vehicle
from autopilot.params.controller import ControllerConfig


@dataclass(frozen=True)
class DaemonConfig:
    controller: ControllerConfig  # the controller YAML; live parameters override what they mirror
    vehicle: Vehicle  # the controller's model of the vehicle
    sim_port: int = 4560
    sim_transport: Literal["udp", "tcp"] = "udp"  # tcp: we connect to a simulator listening there, as PX4 does
    sim_host: str = "127.0.0.1"
    gcs_port: int = 14550
    api_port: int = 14540
    host: str = "127.0.0.1"
    log_dir: Path = Path("logs")
    params_file: Path | None = None
    signing_key: bytes | None = None  # MAVLink 2 signing on the GCS and API links (autopilot/mavlink/signing.py)
    gcs_sysids: frozenset[int] | None = None  # only these system ids may change state (None = any)
