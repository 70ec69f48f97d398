"""Machine instructions per FlightCore.step, counted by valgrind's callgrind: a load-independent cost.

Timing on this shared 2-core VM moves by 10-20 % with whatever else runs;
the instruction count of the same work does not (about +-1 % run to run).
It replays the steps of ``bench_core.bench_controller`` (a double flip
through the core) in a child process twice, with ``--steps`` more steps the
second time, and divides the difference. Needs valgrind on PATH.
``python -m benchmarks.instructions [--steps N]``; ``make bench`` prints the
realistic controller's count over 4000 steps beside issue 13's starting figure
and budget (``bench_rows``), and leaves the row out without valgrind.

``--profiles`` counts the whole in-process loop instead (plant, sensors, core,
record: ``run_offline``) on the paper's double flip on each vehicle profile
(``bench_core.PROFILE_FLIPS``), flown by ADRC and by the PID: one run and two
runs of the flight, the difference divided by its steps. Issue 12's "the
realistic profile costs at most 40 % more", as a count the VM's load and
speed do not move.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys

from benchmarks.bench_core import Row
from sitl.paths import REPO

WARMUP = 2000  # steps replayed in both runs: imports, recording and specialisation cancel out

CHILD = """
import copy, sys
sys.path.insert(0, {repo!r})
import benchmarks.bench_core as bench
from autopilot.core.flight_core import FlightCore
n = int(sys.argv[1])
calls, first = [], []
step = FlightCore.step
def recording(self, imu, sp, dt):
    if not first:
        first.append(copy.deepcopy(self))
    calls.append((imu, copy.copy(sp), dt))
    return step(self, imu, sp, dt)
FlightCore.step = recording
bench.bench_controller({total}, realistic={realistic})
FlightCore.step = step
core = first[0]
for imu, sp, dt in calls[:n]:
    core.step(imu, sp, dt)
"""


def _instructions(script: str, n: int) -> int:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    r = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable, "-c",
                        script, str(n)], capture_output=True, text=True, env=env, check=True)
    m = re.search(r"Collected\s*:\s*(\d+)", r.stderr)
    if m is None:
        raise RuntimeError(f"no callgrind summary in: {r.stderr[-500:]}")
    return int(m.group(1))


LOOP_CHILD = """
import sys
sys.path.insert(0, {repo!r})
from sitl.eval.offline import run_offline
from sitl.eval.scenario import load_scenario
scn = load_scenario({path!r})
for _ in range(int(sys.argv[1])):
    run_offline(scn, {controller!r})
"""


def profile_counts() -> list[tuple[str, str, float]]:
    """(controller, profile, instructions per loop step) for bench_core.PROFILE_FLIPS x (adrc, pid)."""
    from concurrent.futures import ThreadPoolExecutor

    from benchmarks.bench_core import PROFILE_FLIPS
    from sitl.eval.scenario import load_scenario

    out = []
    with ThreadPoolExecutor(2) as pool:  # the one-run and two-run counts side by side: one core each
        for controller in ("adrc", "pid"):
            for profile, path in PROFILE_FLIPS:
                scn = load_scenario(path)
                steps = round(scn.spec.duration_s * scn.rate_hz)
                script = LOOP_CHILD.format(repo=str(REPO), path=str(path), controller=controller)
                one, two = pool.map(lambda k: _instructions(script, k), (1, 2))  # noqa: B023 - used at once
                out.append((controller, profile, (two - one) / steps))
    return out


# Issue 13's starting point: the controller's step at 4259e9f, before its filters and inputs; its budget is
# 1.25 x that. The count moves with the machine (libm, the CPU's ifunc variants: 121,804 where it was first
# counted, 128,025 on the machine of session 25), so it is counted again in the same run from the commit
# itself when the clone has it, and this recorded figure stands in only when it has not.
ISSUE13_START = "4259e9f"
ISSUE13_START_INSTRUCTIONS = 121_804
ISSUE13_BUDGET = 1.25


def step_count(realistic: bool, steps: int, repo: str | None = None) -> float:
    """Instructions per FlightCore.step over ``steps`` steps of the bench's double flip; ``repo``: another tree's
    code (the starting point's bench takes no ``realistic``)."""
    child = CHILD if repo is None else CHILD.replace(", realistic={realistic})", ")")
    script = child.format(repo=repo or str(REPO), total=WARMUP + steps, realistic=realistic)
    return (_instructions(script, WARMUP + steps) - _instructions(script, WARMUP)) / steps


def start_count(steps: int) -> float | None:
    """The starting point's step, counted now from ``git archive ISSUE13_START`` (None: no git, or a clone
    without that commit, such as a shallow one)."""
    import tarfile
    import tempfile

    if shutil.which("git") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", ISSUE13_START],
                                 capture_output=True, check=False)
        if archive.returncode != 0:
            return None
        path = os.path.join(tmp, "start.tar")
        with open(path, "wb") as f:
            f.write(archive.stdout)
        with tarfile.open(path) as tar:  # (our own commit; the "data" filter where this Python has it)
            if hasattr(tarfile, "data_filter"):
                tar.extractall(tmp, filter="data")
            else:
                tar.extractall(tmp)  # noqa: S202
        return step_count(False, steps, repo=tmp)


def bench_rows(quick: bool = False) -> list[Row]:
    """``make bench``'s row: the realistic controller's instructions per step beside issue 13's starting figure
    (none without valgrind, or with --quick: two callgrind runs take about two minutes)."""
    if quick or shutil.which("valgrind") is None:
        return []
    n = step_count(True, 4000) / 1000.0
    counted = start_count(4000)
    start = (counted if counted is not None else ISSUE13_START_INSTRUCTIONS) / 1000.0
    how = "counted now" if counted is not None else "recorded elsewhere"
    return [Row("controller step instructions, realistic (callgrind)", n, n, "k instr",
                f"<= {ISSUE13_BUDGET * start:.0f} k", f"x {n / start:.3f} of {ISSUE13_START}'s {start:.1f} k ({how})")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.instructions", description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10000, help="steps counted (default 10000)")
    ap.add_argument("--profiles", action="store_true",
                    help="count the in-process loop on both vehicle profiles instead (about 3 min)")
    args = ap.parse_args(argv)
    if not 100 <= args.steps <= 100_000:
        ap.error("--steps must be in [100, 100000]")
    if shutil.which("valgrind") is None:
        print("valgrind not found on PATH: install it to count instructions", file=sys.stderr)
        return 2
    if args.profiles:
        counts = profile_counts()
        per = {(c, p): n for c, p, n in counts}
        for c, p, n in counts:
            ratio = f"  x {n / per[(c, 'ideal')]:.3f} ideal" if p != "ideal" else ""
            print(f"in-process loop, paper flip, {p:9s} {c:4s}: {n:,.0f} instructions per step{ratio}")
        return 0
    per = {realistic: step_count(realistic, args.steps) for realistic in (False, True)}
    print(f"FlightCore.step: {per[False]:,.0f} instructions per step "
          f"(callgrind, {args.steps} steps of the bench's double flip, the idealised vehicle's controller)")
    print(f"FlightCore.step with the gyro filters and rotor speeds: {per[True]:,.0f} instructions per step "
          f"(x {per[True] / per[False]:.3f})")
    start = start_count(args.steps)
    if start is None:
        start, how = ISSUE13_START_INSTRUCTIONS, "recorded on another machine: this clone lacks the commit"
    else:
        how = "counted in this run"
    print(f"FlightCore.step at {ISSUE13_START} (issue 13's start): {start:,.0f} instructions per step ({how}); "
          f"the realistic one is x {per[True] / start:.3f} of it (budget x {ISSUE13_BUDGET})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
