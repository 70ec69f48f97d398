"""The ground station's flag types: every value checked at parse time, so a bad one exits 2 with argparse's
message and nothing is sent (autopilot/gcs/cli.py builds the parser from them)."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable

from autopilot.identity.px4_modes import mode_from_name

MODE_NAMES = ("STABILIZED", "ALTCTL", "POSCTL", "ACRO", "OFFBOARD", "AUTO.LOITER", "HOLD", "AUTO.LAND", "AUTO.TAKEOFF")
MAX_RATE_RAD_S = 50.0  # the vehicle drops body-rate setpoints above this
_PARAM_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,15}\Z")


def _number(text: str, lo: float, hi: float, what: str, lo_open: bool = False) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what}: not a number: {text!r}") from None
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo):
        raise argparse.ArgumentTypeError(f"{what} must be in {'(' if lo_open else '['}{lo:g}, {hi:g}]: {text!r}")
    return v


def number(lo: float, hi: float, what: str, lo_open: bool = False) -> Callable[[str], float]:
    return lambda text: _number(text, lo, hi, what, lo_open)


def integer(lo: int, hi: int, what: str) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what}: not an integer: {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{what} must be in [{lo}, {hi}]: {text!r}")
        return v
    return parse


def turns(text: str) -> float:
    v = _number(text, -10.0, 10.0, "turns")
    if v == 0.0:
        raise argparse.ArgumentTypeError("turns must be non-zero (the sign is the direction)")
    return v


def mode_name(text: str) -> str:
    if mode_from_name(text) is None:
        raise argparse.ArgumentTypeError(f"unknown mode {text!r} (one of {', '.join(MODE_NAMES)})")
    return text.strip().upper()


def param_name(text: str) -> str:
    if not _PARAM_NAME.match(text):
        raise argparse.ArgumentTypeError(f"not a parameter name (letters, digits, _; at most 16): {text!r}")
    return text.upper()


def param_value(text: str) -> str:
    _number(text, -math.inf, math.inf, "value")  # finite number; the vehicle's type decides int or float
    return text
