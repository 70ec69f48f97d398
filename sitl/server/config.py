"""``python -m sitl serve`` options: one frozen config object, its argparse flags and validation.

Kept apart from sitl/server/serve.py so building the CLI parser does not import
pymavlink. Every flag is checked by its argparse type (bad values exit 2 with
argparse's message); cross-checks against the scenario raise ConfigError in
``resolve`` (the CLI turns it into exit 2).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

from autopilot.config.schema import ConfigError
from autopilot.realtime import rt_priority
from sitl.paths import SCENARIOS
from sitl.plant.link_fates import Impairment

DEFAULT_SCENARIO = SCENARIOS / "hover_ground.yaml"
DEFAULT_PORT = 4560  # PX4's simulator port
HOST = "127.0.0.1"
RATE_RANGE_HZ = (50.0, 4000.0)  # as the scenario schema's rate_hz
RESEND_AFTER_S = 0.1  # lockstep: resend the current HIL_SENSOR after this much silence
HEARTBEAT_PERIOD_S = 1.0


@dataclass(frozen=True)
class ServeConfig:
    port: int = DEFAULT_PORT
    scenario: Path = DEFAULT_SCENARIO
    vehicle: Path | None = None  # overrides the scenario's plant vehicle
    seed: int | None = None  # None = the scenario's
    speed: float = 1.0  # simulated s per wall s; 0 = as fast as possible
    duration_s: float | None = None  # None = the scenario's
    truth_log: Path | None = None
    rate_hz: float | None = None  # None = the scenario's
    lockstep: bool = True
    truth_hz: float = 50.0  # HIL_STATE_QUATERNION rate; 0 = off
    host: str = HOST
    impairment: Impairment = Impairment()  # wall clock with --no-lockstep, else simulated time (link_fates)
    stats_json: Path | None = None  # counters and round-trip latency written here at exit
    rtt_csv: Path | None = None  # every lockstep round trip, for splitting a run into phases
    rt_priority: int | None = None  # SCHED_FIFO priority (autopilot/realtime.py), None = normal
    tcp: bool = False  # listen on TCP for the controller to connect (PX4's simulator habit), not UDP


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return v


def positive_float(text: str) -> float:
    v = _number(text)
    if not v > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0: {text!r}")
    return v


def non_negative_float(text: str) -> float:
    v = _number(text)
    if v < 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {text!r}")
    return v


def rate_hz(text: str) -> float:
    v = positive_float(text)
    lo, hi = RATE_RANGE_HZ
    if not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"must be in [{lo:g}, {hi:g}] Hz: {text!r}")
    return v


def port(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"port must be in [0, 65535] (0 = ephemeral): {text!r}")
    return v


def seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= v < 2**31:
        raise argparse.ArgumentTypeError(f"seed must be in [0, 2^31): {text!r}")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", type=port, default=DEFAULT_PORT,
                   help=f"UDP (or with --tcp, TCP) port on {HOST} (0 = ephemeral; default {DEFAULT_PORT})")
    p.add_argument("--tcp", action="store_true",
                   help="listen on TCP for the controller to connect, as PX4's simulators do "
                        "(the daemon: --sim tcp:127.0.0.1:PORT)")
    p.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO, help="scenario file (start, disturbance)")
    p.add_argument("--vehicle", type=Path, default=None, help="plant vehicle file, overrides the scenario's")
    p.add_argument("--seed", type=seed, default=None, help="sensor noise seed (default: the scenario's)")
    p.add_argument("--speed", type=non_negative_float, default=1.0,
                   help="simulated time per wall time (1 = real time, 0 = as fast as possible)")
    p.add_argument("--duration", type=positive_float, default=None,
                   help="exit 0 after this many simulated seconds (default: the scenario's)")
    p.add_argument("--truth-log", type=Path, default=None, help="CSV ground-truth log, one row per step")
    p.add_argument("--rate", type=rate_hz, default=None, help="physics/sensor rate, Hz (default: the scenario's)")
    p.add_argument("--no-lockstep", dest="lockstep", action="store_false",
                   help="run on the wall clock, holding the last command")
    p.add_argument("--truth-hz", type=non_negative_float, default=50.0,
                   help="HIL_STATE_QUATERNION rate, Hz (0 = off; >= rate = every step)")
    p.add_argument("--stats-json", type=Path, default=None, help="write counters and round-trip latency here at exit")
    p.add_argument("--rt-priority", type=rt_priority, default=None, metavar="N",
                   help="run under SCHED_FIFO at priority N (1..99; needs root or CAP_SYS_NICE, "
                        "else a warning and normal priority)")
    p.add_argument("--rtt-csv", type=Path, default=None,
                   help="lockstep: write every round trip here at exit (CLOCK_MONOTONIC send time s, round trip us)")
    g = p.add_argument_group("link impairments (both directions unless noted; seeded): on the wall clock with "
                             "--no-lockstep, else in simulated time from the first armed command on")
    g.add_argument("--loss", type=probability, default=0.0, help="probability a datagram is lost")
    g.add_argument("--delay-ms", type=non_negative_float, default=0.0, help="fixed delay, ms")
    g.add_argument("--jitter-ms", type=non_negative_float, default=0.0,
                   help="extra delay uniform in [0, J] ms, order kept")
    g.add_argument("--dup", type=probability, default=0.0, help="probability a datagram arrives twice "
                   "(--no-lockstep only)")
    g.add_argument("--reorder", type=probability, default=0.0,
                   help="probability a datagram is overtaken by the next one (--no-lockstep only)")
    g.add_argument("--stall-at", type=non_negative_float, default=None, metavar="T",
                   help="at simulated time T s the plant stops sending samples for --stall-ms (physics goes on)")
    g.add_argument("--stall-ms", type=non_negative_float, default=100.0, help="IMU stall length, ms (default 100)")
    g.add_argument("--stall-after-arming", action="store_true",
                   help="lockstep: --stall-at counts from the first armed command, not from the start")
    g.add_argument("--link-seed", type=seed, default=0, help="seed of the impairments' RNG (default 0)")


def probability(text: str) -> float:
    v = _number(text)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a probability in [0, 1]: {text!r}")
    return v


def from_args(args: argparse.Namespace) -> ServeConfig:
    imp = Impairment(loss=args.loss, delay_ms=args.delay_ms, jitter_ms=args.jitter_ms, dup=args.dup,
                     reorder=args.reorder, stall_at_s=args.stall_at, stall_ms=args.stall_ms,
                     stall_from_arming=args.stall_after_arming, seed=args.link_seed)
    return ServeConfig(port=args.port, scenario=args.scenario, vehicle=args.vehicle, seed=args.seed,
                       speed=args.speed, duration_s=args.duration, truth_log=args.truth_log,
                       rate_hz=args.rate, lockstep=args.lockstep, truth_hz=args.truth_hz, impairment=imp,
                       stats_json=args.stats_json, rtt_csv=args.rtt_csv, rt_priority=args.rt_priority,
                       tcp=args.tcp)


def check(cfg: ServeConfig) -> ServeConfig:
    """Validate a config built in code (the CLI's types already did this for flags)."""
    lo, hi = RATE_RANGE_HZ
    if cfg.rate_hz is not None and not (lo <= cfg.rate_hz <= hi):
        raise ConfigError(f"rate_hz: {cfg.rate_hz!r} must be in [{lo:g}, {hi:g}] Hz")
    for name in ("speed", "truth_hz"):
        v = getattr(cfg, name)
        if not (math.isfinite(v) and v >= 0.0):
            raise ConfigError(f"{name}: must be finite and >= 0, got {v!r}")
    if cfg.duration_s is not None and not (math.isfinite(cfg.duration_s) and cfg.duration_s > 0.0):
        raise ConfigError(f"duration_s: must be finite and > 0, got {cfg.duration_s!r}")
    if not 0 <= cfg.port <= 65535:
        raise ConfigError(f"port: {cfg.port!r} must be in [0, 65535]")
    problem = cfg.impairment.check()
    if problem:
        raise ConfigError(problem)
    if cfg.impairment.stall_from_arming and (not cfg.lockstep or cfg.impairment.stall_at_s is None):
        raise ConfigError("--stall-after-arming needs --stall-at, in lockstep (the wall clock stalls at its time)")
    if cfg.lockstep and (cfg.impairment.dup or cfg.impairment.reorder):
        raise ConfigError("--dup and --reorder need --no-lockstep: in lockstep the link is impaired in simulated "
                          "time, where only --loss, --delay-ms, --jitter-ms and --stall-at have a meaning")
    return cfg
