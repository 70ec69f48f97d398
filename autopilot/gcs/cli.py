"""``python -m autopilot.gcs``: argparse (every flag validated), the subcommands, printing, exit status.

Exit status: 0 the vehicle did what was asked; 1 it did not (e.g. a flip
aborted) or the port is unusable; 2 bad flags (argparse); 3 no vehicle
within --timeout; 4 a command or value refused (the MAV_RESULT name and
the vehicle's STATUSTEXT reason are printed); 5 a wait timed out. Waits
that take flight time (takeoff, land, flip) get --timeout on top of the
time the flight itself needs.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import math
import os
import sys
from collections.abc import Awaitable, Callable
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs import params
from autopilot.gcs.cli_types import (
    MAX_RATE_RAD_S,
    MODE_NAMES,
    integer,
    mode_name,
    number,
    param_name,
    param_value,
    turns,
)
from autopilot.gcs.connection import MavEndpoint
from autopilot.gcs.errors import EXIT_OK, GcsError
from autopilot.gcs.flip import FlipRequest, fly_flip, plan_flip
from autopilot.gcs.offboard import fly_rates
from autopilot.gcs.vehicle import Vehicle
from autopilot.identity.mav_enums import landed_state_name
from autopilot.identity.px4_modes import mode_from_name
from autopilot.mavlink.signing import SigningKeyError, load_key

M = mavlink
COMMON_DEFAULTS = {"port": 14550, "host": "127.0.0.1", "timeout": 10.0, "sysid": 1, "quiet": False, "key": None}


def build_parser() -> argparse.ArgumentParser:
    # Common flags go before or after the subcommand; SUPPRESS keeps a subparser from resetting them.
    common = argparse.ArgumentParser(add_help=False, argument_default=argparse.SUPPRESS)
    common.add_argument("--port", type=integer(1, 65535, "port"),
                        help="UDP port the vehicle sends its GCS link to (default 14550)")
    common.add_argument("--host", help="address to listen on (default 127.0.0.1)")
    common.add_argument("--timeout", type=number(0.0, 3600.0, "timeout", lo_open=True),
                        help="seconds to wait for the vehicle and for each step (default 10)")
    common.add_argument("--sysid", type=integer(1, 255, "sysid"),
                        help="system id of the vehicle to talk to (default 1); we are 255/190")
    common.add_argument("--key", type=Path, metavar="FILE", help="MAVLink 2 signing key (the vehicle's --signing-key)")
    common.add_argument("-q", "--quiet", action="store_true", help="only results and errors")
    top = argparse.ArgumentParser(prog="python -m autopilot.gcs", parents=[common],
                                  description="Ground station for the ADRC acrobatic autopilot (MAVLink 2 / UDP).")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, help_: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, parents=[common], help=help_, description=help_)

    add("status", "print mode, armed, landed state, altitude and attitude")
    add("arm", "arm the motors").add_argument("--force", action="store_true", help="skip the pre-arm checks")
    add("disarm", "disarm the motors").add_argument("--force", action="store_true", help="even in the air")
    add("mode", "switch flight mode and wait for the heartbeat to show it").add_argument(
        "name", type=mode_name, metavar="NAME", help=", ".join(MODE_NAMES))
    add("takeoff", "take off (must be armed) and wait for AUTO.LOITER at the altitude").add_argument(
        "altitude_m", type=number(0.5, 100.0, "takeoff altitude (m)"), metavar="ALT", help="m above home")
    add("land", "land and wait until on the ground and disarmed")
    param = add("param", "read, write or list parameters")
    psub = param.add_subparsers(dest="param_command", required=True, metavar="ACTION")
    pget = psub.add_parser("get", parents=[common], help="print one parameter")
    pget.add_argument("name", type=param_name, metavar="NAME")
    pset = psub.add_parser("set", parents=[common], help="write one parameter and check the echo")
    pset.add_argument("name", type=param_name, metavar="NAME")
    pset.add_argument("value", type=param_value, metavar="VALUE")
    psub.add_parser("list", parents=[common], help="print every parameter")
    rates = add("rates", "fly OFFBOARD body rates for a while, then AUTO.LOITER")
    for axis in ("roll", "pitch", "yaw"):
        rates.add_argument(f"{axis}_rad_s", type=number(-MAX_RATE_RAD_S, MAX_RATE_RAD_S, f"{axis} rate (rad/s)"),
                           metavar=axis.upper(), help=f"{axis} rate, rad/s (FRD)")
    rates.add_argument("thrust", type=number(0.0, 1.0, "thrust"), metavar="THRUST", help="collective 0..1 of max")
    rates.add_argument("--duration", dest="duration_s", type=number(0.0, 600.0, "duration (s)", lo_open=True),
                       required=True, help="seconds in OFFBOARD")
    flip = add("flip", "arm, take off (or from a hover), flip, land; print the path, rotation, altitude loss")
    flip.add_argument("--axis", choices=("roll", "pitch"), required=True)
    flip.add_argument("--turns", type=turns, required=True, help="signed turns (negative: back-flip)")
    flip.add_argument("--alt", dest="altitude_m", metavar="M", type=number(0.5, 100.0, "flip altitude (m)"),
                      default=5.0, help="altitude above home to flip at, m (default 5)")
    flip.add_argument("--rate-max", dest="rate_max_rad_s", metavar="W",
                      type=number(0.0, 60.0, "rate max (rad/s)", lo_open=True), default=0.0,
                      help="peak rate, rad/s (default: the vehicle's FLIP_W_MAX)")
    flip.add_argument("--ramp", dest="ramp_s", metavar="T", type=number(0.0, 2.0, "ramp (s)", lo_open=True),
                      default=0.0, help="rate ramp time, s (default: the vehicle's FLIP_RAMP_T)")
    flip.add_argument("--stream", action="store_true", help="stream eq 14 w_d(t) from the ground (OFFBOARD)")
    watch = add("watch", "print telemetry until Ctrl-C or --duration")
    watch.add_argument("--duration", dest="duration_s", type=number(0.0, 1e6, "duration (s)", lo_open=True))
    watch.add_argument("--rate", dest="rate_hz", type=number(0.0, 50.0, "rate (Hz)", lo_open=True), default=2.0,
                       help="lines per second (default 2)")
    return top


def parse_args(argv: list[str] | None) -> tuple[argparse.Namespace, argparse.ArgumentParser]:
    parser = build_parser()
    args = parser.parse_args(argv)
    for name, default in COMMON_DEFAULTS.items():  # not set_defaults: the parent's actions are shared objects
        if not hasattr(args, name):
            setattr(args, name, default)
    try:
        if args.key is not None:
            load_key(args.key)
        if args.command == "flip":
            flip_request(args).spec()
    except (ValueError, SigningKeyError) as exc:
        parser.error(f"--key {exc}" if isinstance(exc, SigningKeyError) else f"flip: {exc}")
    return args, parser


def flip_request(args: argparse.Namespace) -> FlipRequest:
    return FlipRequest(axis=("roll", "pitch").index(args.axis), turns=args.turns, altitude_m=args.altitude_m,
                       rate_max_rad_s=args.rate_max_rad_s, ramp_s=args.ramp_s, stream=args.stream)


# -- subcommands ------------------------------------------------------------------------------------------
def _state_line(v: Vehicle) -> str:
    att = v.attitude
    angles = " ".join(f"{n} {math.degrees(a):+6.1f}" for n, a in zip(("roll", "pitch", "yaw"),
                      (att.roll_rad, att.pitch_rad, att.yaw_rad))) if att else "attitude ?"
    return (f"{v.mode_name:<12} {'ARMED' if v.armed else 'disarmed':<8} "
            f"{landed_state_name(v.landed_state):<9} alt {v.altitude_m:6.2f} m  {angles} deg")


async def cmd_status(v: Vehicle, args: argparse.Namespace) -> int:
    # All three are streamed by default (>= 2 Hz): waiting for the streams needs no REQUEST_MESSAGE.
    wanted = ("EXTENDED_SYS_STATE", "ATTITUDE", "LOCAL_POSITION_NED")
    await v.wait_state(lambda s: all(k in s.link.latest for k in wanted), ", ".join(wanted))
    att = v.attitude
    assert att is not None
    print(f"vehicle   system {v.link.target_system}, mode {v.mode_name}")
    print(f"armed     {'yes' if v.armed else 'no'}")
    print(f"landed    {landed_state_name(v.landed_state)}")
    print(f"altitude  {v.altitude_m:.2f} m")
    print(f"attitude  roll {math.degrees(att.roll_rad):+.1f} pitch {math.degrees(att.pitch_rad):+.1f} "
          f"yaw {math.degrees(att.yaw_rad):+.1f} deg")
    return EXIT_OK


async def cmd_arm(v: Vehicle, args: argparse.Namespace) -> int:
    await v.arm(args.force)
    print("armed")
    return EXIT_OK


async def cmd_disarm(v: Vehicle, args: argparse.Namespace) -> int:
    await v.disarm(args.force)
    print("disarmed")
    return EXIT_OK


async def cmd_mode(v: Vehicle, args: argparse.Namespace) -> int:
    mode = mode_from_name(args.name)
    assert mode is not None
    await v.set_mode(args.name, mode)
    print(f"mode {mode.px4_name}")
    return EXIT_OK


async def cmd_takeoff(v: Vehicle, args: argparse.Namespace) -> int:
    await v.takeoff(args.altitude_m)
    print(f"hovering in {v.mode_name} at {v.altitude_m:.2f} m")
    return EXIT_OK


async def cmd_land(v: Vehicle, args: argparse.Namespace) -> int:
    await v.land()
    print("landed, disarmed")
    return EXIT_OK


def _fmt(p: params.Param) -> str:
    return f"{p.name} {p.value if p.is_int else str(np.float32(p.value))}"  # shortest float32 repr


async def cmd_param(v: Vehicle, args: argparse.Namespace) -> int:
    if args.param_command == "get":
        print(_fmt(await params.get(v.link, args.name, v.timeout_s)))
    elif args.param_command == "set":
        print(_fmt(await params.set_value(v.link, args.name, args.value, v.timeout_s)))
    else:
        for p in await params.list_all(v.link, v.timeout_s):
            print(_fmt(p))
    return EXIT_OK


async def cmd_rates(v: Vehicle, args: argparse.Namespace) -> int:
    await fly_rates(v, (args.roll_rad_s, args.pitch_rad_s, args.yaw_rad_s), args.thrust, args.duration_s)
    print(f"OFFBOARD rates for {args.duration_s:g} s done; now {v.mode_name} at {v.altitude_m:.2f} m")
    return EXIT_OK


async def cmd_flip(v: Vehicle, args: argparse.Namespace) -> int:
    req = flip_request(args)
    plan = await plan_flip(v, req)  # Refused (exit 4, the reason on stderr) when no path fits
    print(f"flip path: {plan.describe()}", flush=True)
    r = await fly_flip(v, req, plan)
    print(f"flip {args.axis} {req.turns:+g} turn(s) {'streamed' if req.stream else 'onboard'}: "
          f"rotation {r.rotation_deg:+.0f} deg (from {r.samples} attitude samples), "
          f"max altitude loss {r.altitude_loss_m:.2f} m; landed and disarmed")
    return EXIT_OK


async def cmd_watch(v: Vehicle, args: argparse.Namespace) -> int:
    v.link.add_listener(lambda m: print(f"[vehicle] {m.text}", flush=True) if m.get_type() == "STATUSTEXT" else None)
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    while args.duration_s is None or loop.time() - t0 < args.duration_s:
        print(f"{loop.time() - t0:7.1f} s  {_state_line(v)}", flush=True)
        await asyncio.sleep(1.0 / args.rate_hz)
    return EXIT_OK


COMMANDS: dict[str, Callable[[Vehicle, argparse.Namespace], Awaitable[int]]] = {
    "status": cmd_status, "arm": cmd_arm, "disarm": cmd_disarm, "mode": cmd_mode, "takeoff": cmd_takeoff,
    "land": cmd_land, "param": cmd_param, "rates": cmd_rates, "flip": cmd_flip, "watch": cmd_watch}


async def run(args: argparse.Namespace) -> int:
    link = MavEndpoint(target_system=args.sysid, key=args.key and load_key(args.key))
    await link.open(args.port, args.host)
    try:
        await link.wait_heartbeat(args.timeout)
        return await COMMANDS[args.command](Vehicle(link, args.timeout), args)
    finally:
        link.close()


def main(argv: list[str] | None = None) -> int:
    args, _ = parse_args(argv)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO, stream=sys.stderr,
                        format="%(message)s")
    if args.quiet:
        logging.getLogger("autopilot.gcs.connection").setLevel(logging.WARNING)
    try:
        return asyncio.run(run(args))
    except GcsError as exc:
        print(f"gcs {args.command}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        return EXIT_OK if args.command == "watch" else 130
    except BrokenPipeError:  # `... | head`: the reader left; not an error of ours
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - stop the interpreter's flush at exit from failing
        return EXIT_OK
