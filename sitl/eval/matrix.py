"""The evaluation matrix: its file (config/matrix.yaml, schema ``MatrixFile``) and its results.

The matrix names scenario files, controllers (a kind plus optional gain
overrides, so a high-gain PID is a second baseline rather than code), the
scenarios the paper's figures are drawn from, the acceptance ratios and the
sweeps (sitl/eval/sweep.py: one plant field stepped through values).
``MatrixResult`` holds one offline run per (scenario, controller) cell and
the sweeps' runs; it is what sitl/eval/evaluate.py flies and
sitl/eval/report.py and sitl/eval/figures.py read.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from autopilot.config.schema import ConfigError, spec
from autopilot.config.yaml_files import load_yaml
from sitl.eval.offline import OfflineResult
from sitl.eval.scenario import Scenario, load_scenario
from sitl.eval.sweep import SweepEntry, SweepResult, check

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ControllerEntry:
    name: str = spec(doc="column key, e.g. adrc, pid, pid_hot")
    kind: str = spec(choices=("adrc", "pid"))
    label: str = spec("", doc="what the report calls it")
    pid_p_1_s: Vec3 | None = spec(None, lo=0.0, hi=1000.0, unit="1/s", doc="PID P override; null = config")
    pid_i_1_s2: Vec3 | None = spec(None, lo=0.0, hi=1e4, unit="1/s^2", doc="PID I override; null = config")


@dataclass(frozen=True)
class ScenarioEntry:
    file: str = spec(doc="scenario file, relative to the matrix file")
    label: str = spec("", doc="row label in the report")


@dataclass(frozen=True)
class FigureSources:
    disturbance: str | None = spec(None, doc="Fig 2 (zeta vs zeta^, ISE(t)); null = no figure")
    flip: str | None = spec(None, doc="Figs 3 and 4 (w_d vs w; attitude, rates, altitude, vz)")


@dataclass(frozen=True)
class AcceptanceEntry:
    scenario: str = spec(doc="scenario name")
    max_ratio: float = spec(lo=0.0, hi=100.0, doc="RMS rate error, first controller / reference, at most")


@dataclass(frozen=True)
class MatrixFile:
    controllers: tuple[ControllerEntry, ...] = spec(doc="first is the one under test (ADRC)")
    scenarios: tuple[ScenarioEntry, ...] = spec()
    reference: str = spec("pid", doc="controller the headline ratio divides by")
    figures: FigureSources = spec(FigureSources())
    acceptance: tuple[AcceptanceEntry, ...] = spec(())
    sweeps: tuple[SweepEntry, ...] = spec((), doc="one plant field stepped through values (sitl/eval/sweep.py)")


@dataclass(frozen=True)
class Cell:
    scenario: str  # scenario name
    controller: str  # ControllerEntry.name
    result: OfflineResult


@dataclass
class MatrixResult:
    matrix: MatrixFile
    labels: dict[str, str]  # scenario name -> row label
    controllers: tuple[ControllerEntry, ...]
    cells: dict[tuple[str, str], Cell]
    scenarios: dict[str, Scenario]
    sweeps: list[SweepResult] = field(default_factory=list)

    def metric(self, scenario: str, controller: str, key: str) -> float:
        return float(getattr(self.cells[(scenario, controller)].result.metrics, key))


def load_matrix(path: str | Path) -> tuple[MatrixFile, Path]:
    path = Path(path)
    m = load_yaml(MatrixFile, path)
    names = [c.name for c in m.controllers]
    if not names or len(set(names)) != len(names):
        raise ConfigError(f"{path}: controllers: need at least one, with distinct names")
    if m.reference not in names:
        raise ConfigError(f"{path}: reference: {m.reference!r} is not one of {', '.join(names)}")
    for entry in m.sweeps:
        try:
            check(entry, load_scenario(path.parent / entry.scenario), names)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}") from None
    if len({e.name for e in m.sweeps}) != len(m.sweeps):
        raise ConfigError(f"{path}: sweeps: names must be distinct (each names its figure)")
    return m, path.parent


def configured(scn: Scenario, entry: ControllerEntry) -> Scenario:
    """The scenario with the controller's gain overrides applied (the plant is untouched)."""
    changes = {k: v for k, v in (("p_1_s", entry.pid_p_1_s), ("i_1_s2", entry.pid_i_1_s2)) if v is not None}
    if not changes:
        return scn
    pid = dataclasses.replace(scn.controller.pid, **changes)
    return dataclasses.replace(scn, controller=dataclasses.replace(scn.controller, pid=pid))
