"""``python -m sitl evaluate``: fly a scenario x controller matrix in-process, write report.md and figures.

The matrix (config/matrix.yaml, sitl/eval/matrix.py) names scenario files,
controllers, the scenarios the paper's figures are drawn from and the
sweeps. Each cell is one offline run (sitl/eval/offline.py) with its full
record; sitl/eval/report.py turns the metrics into tables with ratio columns
and sitl/eval/figures.py draws Figs 2-4. Each sweep point is one offline run
per controller with the plant's field set (sitl/eval/sweep.py: its table and
figure). Runs are sequential and deterministic.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from sitl.eval.figures import draw_figures
from sitl.eval.matrix import Cell, MatrixFile, MatrixResult, configured, load_matrix
from sitl.eval.offline import OfflineResult, run_offline
from sitl.eval.report import write_report
from sitl.eval.scenario import Scenario, load_scenario
from sitl.eval.sweep import SweepResult, SweepRow, entry_base, points, scenario_at
from sitl.eval.sweep import draw as draw_sweep
from sitl.paths import CONFIG, OUT

log = logging.getLogger(__name__)
DEFAULT_MATRIX = CONFIG / "matrix.yaml"
DEFAULT_OUT = OUT / "eval"


def run_matrix(matrix: MatrixFile, base: Path) -> MatrixResult:
    cells: dict[tuple[str, str], Cell] = {}
    labels: dict[str, str] = {}
    scenarios: dict[str, Scenario] = {}
    for entry in matrix.scenarios:
        scn = load_scenario(base / entry.file)
        name = scn.spec.name
        scenarios[name] = scn
        labels[name] = entry.label or name
        for ctrl in matrix.controllers:
            log.info("flying %s / %s", name, ctrl.name)
            result = run_offline(configured(scn, ctrl), ctrl.kind)
            cells[(name, ctrl.name)] = Cell(name, ctrl.name, result)
    return MatrixResult(matrix, labels, matrix.controllers, cells, scenarios)


def run_sweeps(matrix: MatrixFile, base: Path) -> list[SweepResult]:
    """Every sweep of the matrix: each point flown by the sweep's controllers, the plant's field set."""
    by_name = {c.name: c for c in matrix.controllers}
    out = []
    for entry in matrix.sweeps:
        scn = load_scenario(base / entry.scenario)
        fixed = entry_base(entry, scn)
        rows = []
        for label, value, field, set_to in points(entry):
            at = scenario_at(fixed, field, set_to)
            log.info("sweep %s: %s = %g (%s)", entry.name, field, set_to, label)
            flown = {c: [run_offline(configured(at, by_name[c]), by_name[c].kind, seed=seed) for seed in entry.seeds]
                     for c in entry.controllers}
            rows.append(SweepRow(label, value, flown))
        out.append(SweepResult(entry, scn.spec.name, rows))
    return out


def figure_run(matrix: MatrixFile, base: Path, which: str,
               done: MatrixResult) -> tuple[Scenario, dict[str, OfflineResult]] | None:
    """Records for one figure: from the matrix when the scenario is in it, flown now otherwise."""
    rel = getattr(matrix.figures, which)
    if rel is None:
        return None
    scn = load_scenario(base / rel)
    out = {}
    for ctrl in matrix.controllers:
        cell = done.cells.get((scn.spec.name, ctrl.name))
        out[ctrl.name] = cell.result if cell is not None else run_offline(configured(scn, ctrl), ctrl.kind)
    return scn, out


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--matrix", type=Path, default=DEFAULT_MATRIX, help="matrix file (config/matrix.yaml)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="directory for report.md and the PNGs")


def cmd_evaluate(args: argparse.Namespace) -> int:
    matrix, base = load_matrix(args.matrix)
    result = run_matrix(matrix, base)
    result.sweeps = run_sweeps(matrix, base)
    args.out.mkdir(parents=True, exist_ok=True)
    figs = draw_figures(args.out, figure_run(matrix, base, "disturbance", result),
                        figure_run(matrix, base, "flip", result), matrix.controllers)
    figs += [draw_sweep(args.out, s) for s in result.sweeps]
    report = write_report(args.out / "report.md", result, figs, args.matrix)
    print(f"report: {report}")
    for f in figs:
        print(f"figure: {args.out / f}")
    return 0
