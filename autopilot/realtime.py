"""Real-time scheduling for a process that runs a control loop: SCHED_FIFO at a chosen priority.

``--rt-priority N`` on the daemon and on the SITL. This is what ArduPilot's
Linux HAL does for its main loop, and PX4 on Linux for its work queues: a
FIFO task runs ahead of every ordinary (CFS) process on its core, so other
processes on the machine (ground stations, tools, a compiler) cannot delay a
control step. benchmarks/bench_load.py measures the loop with ten
ground-station clients both ways (README, "Robustness").

It needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least N. When the OS
refuses, the process says why and runs on at normal priority (ArduPilot
warns and goes on as well): a flight at normal priority still works. The
kernel's RT throttling (sched_rt_runtime_us, 95 % by default) keeps a FIFO
process from starving the machine if it ever spins.
"""

from __future__ import annotations

import argparse
import logging
import os
from collections.abc import Callable

PRIORITY_RANGE = (1, 99)  # SCHED_FIFO on Linux

Setter = Callable[[int, int, "os.sched_param"], None]


def rt_priority(text: str) -> int:
    """argparse type of ``--rt-priority``."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    lo, hi = PRIORITY_RANGE
    if not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"SCHED_FIFO priority must be {lo}..{hi}: {text!r}")
    return v


def request_fifo(priority: int, setter: Setter | None = None) -> str | None:
    """Put this process under SCHED_FIFO at ``priority``: None when done, else why not (for the caller to log)."""
    setter = setter if setter is not None else getattr(os, "sched_setscheduler", None)
    policy = getattr(os, "SCHED_FIFO", None)
    if setter is None or policy is None:
        return "SCHED_FIFO is not available on this OS"
    try:
        setter(0, policy, os.sched_param(priority))
    except PermissionError:
        return "not permitted (needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least the priority)"
    except OSError as exc:
        return f"refused: {exc}"
    return None


def apply_rt_priority(priority: int | None, log: logging.Logger, setter: Setter | None = None) -> bool:
    """``--rt-priority``: request it (if given) and say the outcome in ``log``; True when FIFO was granted."""
    if priority is None:
        return False
    why = request_fifo(priority, setter)
    if why is None:
        log.info("realtime: SCHED_FIFO priority %d", priority)
        return True
    log.warning("realtime: SCHED_FIFO priority %d %s; running at normal priority", priority, why)
    return False
