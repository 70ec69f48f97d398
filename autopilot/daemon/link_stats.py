"""The daemon's link counters at exit: ``links.json`` beside latency.json, and one summary log line.

Per link (sim, gcs, api): frames received, frames rejected (by reason) and
frames sent; the handler's refused setpoints and commands; signing refusals
by reason and ignored unsigned heartbeats; the sim link's IMU stream
(control steps, samples missing, reordered, resent); steps whose IMU sample
waited for ground-link work to end (``steps_behind_ground_work``); the
plant's MAVLink 1 and signed frames, and over TCP the connections made,
the junk bytes skipped between frames and the frames dropped while not
connected (``sim_tcp``). What the
fuzz and load benchmarks read, and what SYS_STATUS errors_comm sums up in
flight.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from autopilot.daemon.ground_pump import GroundPump
from autopilot.daemon.sim_link import SimStepper
from autopilot.mavlink.command_handler import Counters
from autopilot.mavlink.link import MavLink
from autopilot.mavlink.signing import SigningGate
from autopilot.mavlink.tcp_link import TcpClientLink

log = logging.getLogger(__name__)


def link_stats(links: dict[str, MavLink], counters: Counters, gate: SigningGate, pump: GroundPump,
               steps_behind_ground_work: int, stepper: SimStepper | None,
               sim_tcp: TcpClientLink | None = None) -> dict[str, Any]:
    st = stepper
    tcp = ({"connects": sim_tcp.connects, "junk_bytes": sim_tcp.splitter.junk_bytes,
            "dropped_unconnected": sim_tcp.dropped_unconnected} if sim_tcp is not None else None)
    return {
        "links": {n: {"received": k.received, "rejected": k.rejected, "sent": k.sent, "reasons": dict(k.reasons)}
                  for n, k in links.items()},
        "setpoints_rejected": counters.setpoints_rejected,
        "commands_refused": counters.commands_refused,
        "signing_refused": dict(gate.refused), "heartbeats_ignored": gate.ignored_heartbeats,
        "param_lists_dropped": pump.streams_dropped, "inbox_dropped": pump.inbox_dropped,
        "steps_behind_ground_work": steps_behind_ground_work,
        "steps": st.steps if st else 0, "imu_missing": st.imu_watch.missing_total if st else 0,
        "imu_reordered": st.imu_watch.stale_total if st else 0, "imu_resent": st.duplicates if st else 0,
        "plant_mavlink1": st.frames.mavlink1 if st else 0, "plant_signed": st.frames.signed if st else 0,
        "sim_tcp": tcp}


def write_link_stats(stats: dict[str, Any], signing_active: bool, path: Path) -> None:
    log.info("links: %s%s", ", ".join(f"{n} received {v['received']} rejected {v['rejected']}"
                                      for n, v in stats["links"].items()),
             f"; signing refused {stats['signing_refused']}" if signing_active else "")
    try:
        path.write_text(json.dumps(stats))
    except OSError as exc:
        log.error("could not write %s: %s", path, exc)
