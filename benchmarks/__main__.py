"""``make bench``: cost of the control step, the plant, the closed loop and the MAVLink path.

Every figure is printed next to a floor measured in the same run (a bare
pymavlink pack, a raw UDP round trip), because on a shared 2-core VM the
ratios are what stays comparable from run to run. Targets from the issues
are shown beside each figure; a missed target is reported, not hidden.
"""

from __future__ import annotations

import argparse
import sys

from benchmarks import bench_answer, bench_core, bench_link, bench_load, bench_ulog, instructions


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    p.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    p.add_argument("--skip-udp", action="store_true", help="only the in-process figures (no sockets, UDP or TCP)")
    p.add_argument("--only-answer", action="store_true", help="only the answer-time budget (bench_answer)")
    args = p.parse_args(argv)
    rows: list[bench_core.Row] = []
    if args.only_answer:
        print(bench_core.format_rows(bench_answer.run(quick=args.quick)))
        return 0
    rows += bench_core.run(quick=args.quick)
    rows += instructions.bench_rows(quick=args.quick)
    if not args.skip_udp:
        rows += bench_link.run(quick=args.quick)
        rows += bench_load.run(quick=args.quick)
        rows += bench_answer.run(quick=args.quick)
        rows += bench_ulog.run(quick=args.quick)
    print(bench_core.format_rows(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
