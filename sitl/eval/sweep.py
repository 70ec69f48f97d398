"""Sweeps of the evaluation: one scenario flown with one plant vehicle field stepped through values.

A sweep is data (``sweeps:`` in config/matrix.yaml, schema ``SweepEntry``): a scenario, a vehicle field by
its path in the vehicle file (``noise.gyro_noise_rad_s``, ``motor.current_max_a``), the values, and
extra labelled points (the motor torque sweep's "no torque limit", at 200 A). Only the plant changes;
the controller keeps the scenario's model of the vehicle, so a sweep shows today's controller and
defaults against a plant that drifts from what it assumes. Every point is validated at load as the
vehicle file itself would be (``vehicle_with``: the same schema and bounds), so a bad path or value
fails naming the sweep, not mid-run.

This module holds the schema, the override and the results' table and figure; sitl/eval/evaluate.py
flies the points with the matrix's controllers.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autopilot.config.schema import ConfigError, from_mapping, spec
from autopilot.core.vehicle import Vehicle
from autopilot.params.controller import ControllerConfig
from autopilot.params.defs import VEHICLE_FIELDS
from sitl.eval.offline import OfflineResult
from sitl.eval.scenario import Scenario

CONTROLLER_PREFIX = "controller."


@dataclass(frozen=True)
class SweepPoint:
    label: str = spec(doc="what the report calls the point, e.g. no torque limit")
    field: str = spec(doc="vehicle field path, e.g. motor.kv_rpm_v, or controller.<path> for the controller's")
    value: float = spec(lo=-1e9, hi=1e9, doc="its value at this point")


@dataclass(frozen=True)
class SweepEntry:
    name: str = spec(doc="key, e.g. gyro_noise; the figure is sweep_<name>.png")
    scenario: str = spec(doc="scenario file, relative to the matrix file")
    field: str = spec(doc="plant vehicle field path, e.g. noise.gyro_noise_rad_s")
    values: tuple[float, ...] = spec(lo=-1e9, hi=1e9, doc="the field's values, in order")
    label: str = spec("", doc="what the swept quantity is, for the report's title and axis")
    unit: str = spec("", doc="the field's unit, for the report")
    extra: tuple[SweepPoint, ...] = spec((), doc="labelled points besides the values (another field set)")
    controllers: tuple[str, ...] = spec(("adrc", "pid"), doc="matrix controller names flown at every point")
    seeds: tuple[int, ...] = spec((1,), lo=0, hi=2**31 - 1,
                                  doc="sensor seeds: every point flown once per seed, the table shows the median")
    fixed: tuple[SweepPoint, ...] = spec((), doc="fields set at every point first (e.g. the noise level of an "
                                             "observer-bandwidth sweep)")


@dataclass(frozen=True)
class SweepRow:
    label: str  # the value as text, or the extra point's label
    value: float  # the swept field's value (nan for an extra point)
    results: dict[str, list[OfflineResult]]  # by controller name, one per seed

    def median(self, controller: str, metric: str) -> float:
        return float(statistics.median(getattr(r.metrics, metric) for r in self.results[controller]))

    def spread(self, controller: str, metric: str) -> tuple[float, float]:
        xs = [getattr(r.metrics, metric) for r in self.results[controller]]
        return min(xs), max(xs)


@dataclass(frozen=True)
class SweepResult:
    entry: SweepEntry
    scenario: str  # its name
    rows: list[SweepRow]


def _as_mapping(obj: Any) -> Any:
    if isinstance(obj, tuple):  # a list of sections (the vehicle's rotors)
        return tuple(_as_mapping(o) for o in obj)
    return {f.name: _as_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj)} \
        if dataclasses.is_dataclass(obj) else obj


def _set_path(data: dict[str, Any], path: str, value: float, label: str, what: str) -> None:
    """Set the field at dotted ``path`` of the nested mapping ``data`` (a file's, ``what``) to ``value``: a
    switch (bool) from 0 or 1, an int from a whole number, else the float; ``label`` names it in errors."""
    node, keys = data, path.split(".")
    for key in keys[:-1]:
        if not isinstance(node.get(key), dict):
            raise ConfigError(f"{label}: {key!r} is not a section of the {what}")
        node = node[key]
    if keys[-1] not in node or isinstance(node[keys[-1]], dict):
        raise ConfigError(f"{label}: not a field of the {what}")
    old = node[keys[-1]]
    if isinstance(old, bool) and value in (0.0, 1.0):  # a switch: 0 off, 1 on
        node[keys[-1]] = bool(value)
    elif isinstance(old, int) and not isinstance(old, bool) and float(value).is_integer():
        node[keys[-1]] = int(value)
    else:
        node[keys[-1]] = value


def vehicle_with(vehicle: Vehicle, path: str, value: float) -> Vehicle:
    """``vehicle`` with the field at ``path`` (dotted, as in the vehicle file) set to ``value``, validated by
    the vehicle file's own schema and bounds (autopilot.params.defs.VEHICLE_FIELDS)."""
    data = _as_mapping(vehicle)
    _set_path(data, path, value, path, "vehicle file")
    return from_mapping(Vehicle, data, fields=VEHICLE_FIELDS)


def points(entry: SweepEntry) -> list[tuple[str, float, str, float]]:
    """(label, swept value or nan, field, value) of every point: the values, then the extra points."""
    out = [(f"{v:g}", float(v), entry.field, float(v)) for v in entry.values]
    return out + [(p.label, math.nan, p.field, p.value) for p in entry.extra]


def check(entry: SweepEntry, scn: Scenario, controllers: Sequence[str]) -> None:
    """Fail at load, naming the sweep, on an unknown controller or a point the vehicle file would refuse."""
    for name in entry.controllers:
        if name not in controllers:
            raise ConfigError(f"sweeps.{entry.name}: controller {name!r} is not one of {', '.join(controllers)}")
    for label, _, field, value in [*points(entry), *((p.label, 0.0, p.field, p.value) for p in entry.fixed)]:
        try:
            scenario_at(scn, field, value)
        except ConfigError as exc:
            raise ConfigError(f"sweeps.{entry.name}: point {label}: {exc}") from None


def controller_with(cfg: ControllerConfig, path: str, value: float) -> ControllerConfig:
    """``cfg`` with the field at ``path`` (dotted, as in the controller file) set, validated by its schema."""
    data = _as_mapping(cfg)
    _set_path(data, path, value, f"{CONTROLLER_PREFIX}{path}", "controller file")
    return from_mapping(ControllerConfig, data)


def scenario_at(scn: Scenario, field: str, value: float) -> Scenario:
    """``plant_at``, or for ``controller.<path>`` the controller's config (the plant untouched)."""
    if field.startswith(CONTROLLER_PREFIX):
        return dataclasses.replace(scn, controller=controller_with(scn.controller, field[len(CONTROLLER_PREFIX):],
                                                                   value))
    return plant_at(scn, field, value)


def entry_base(entry: SweepEntry, scn: Scenario) -> Scenario:
    """The scenario with the sweep's ``fixed`` fields set."""
    for p in entry.fixed:
        scn = scenario_at(scn, p.field, p.value)
    return scn


def plant_at(scn: Scenario, field: str, value: float) -> Scenario:
    """The scenario with its plant's ``field`` set (the motor-lag rule of the scenario kept); model untouched."""
    return dataclasses.replace(scn, vehicle=vehicle_with(scn.vehicle, field, value))


def _num(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{x:.3g}"


def table(res: SweepResult) -> list[str]:
    """Rows = points; per controller the median RMS rate error over the seeds (its range with several), the
    first / the second's median RMS, and the median altitude lost."""
    ctrls, several = res.entry.controllers, len(res.entry.seeds) > 1
    unit = f" ({res.entry.unit})" if res.entry.unit else ""
    rms_name = "median RMS (min-max)" if several else "RMS"
    cols = [f"{c} {rms_name} (rad/s)" for c in ctrls] + ([f"{ctrls[0]}/{ctrls[1]}"] if len(ctrls) > 1 else [])
    cols += [f"{c} altitude lost (m)" for c in ctrls]
    lines = [f"| {res.entry.field}{unit} | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for row in res.rows:
        rms = [row.median(c, "rms_rate_error_rad_s") for c in ctrls]
        cells = []
        for c, v in zip(ctrls, rms):
            lo, hi = row.spread(c, "rms_rate_error_rad_s")
            cells.append(f"{_num(v)} ({_num(lo)}-{_num(hi)})" if several else _num(v))
        ratio = [_num(rms[0] / rms[1]) if rms[1] > 0 else "-"] if len(ctrls) > 1 else []
        lost = [f"{row.median(c, 'altitude_lost_m'):.2f}" for c in ctrls]
        lines.append("| " + " | ".join([row.label, *cells, *ratio, *lost]) + " |")
    return lines


def section(results: Sequence[SweepResult]) -> list[str]:
    out: list[str] = []
    for res in results:
        e = res.entry
        extra = "; ".join(f"{p.label} = `{p.field}: {p.value:g}`" for p in e.extra)
        out += [f"### RMS rate error against {e.label or e.field}", "",
                f"`{res.scenario}` with the plant's `{e.field}` set to each value (the controller's model and "
                f"defaults unchanged), sensor seeds {', '.join(map(str, e.seeds))}."
                + (f" Extra points: {extra}." if extra else ""),
                "", *table(res), "", f"![sweep_{e.name}.png](sweep_{e.name}.png)", ""]
    return out


def draw(out_dir: Path, res: SweepResult) -> str:
    """sweep_<name>.png: RMS rate error against the swept value per controller; extra points as dotted lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    name = f"sweep_{res.entry.name}.png"
    fig, ax = plt.subplots(figsize=(7, 4))
    swept = [r for r in res.rows if math.isfinite(r.value)]
    for i, c in enumerate(res.entry.controllers):
        color = f"C{i}"
        med = [r.median(c, "rms_rate_error_rad_s") for r in swept]
        lo, hi = zip(*(r.spread(c, "rms_rate_error_rad_s") for r in swept)) if swept else ((), ())
        err = [[m - a for m, a in zip(med, lo)], [b - m for m, b in zip(med, hi)]]
        ax.errorbar([r.value for r in swept], med, yerr=err, fmt="o-", color=color, capsize=3,
                    label=f"{c} (median, min-max over seeds)")
        for k, extra in enumerate(r for r in res.rows if not math.isfinite(r.value)):
            ax.axhline(extra.median(c, "rms_rate_error_rad_s"), color=color, ls=(0, (1, 1 + k)),
                       label=f"{c}, {extra.label}")
    unit = f" ({res.entry.unit})" if res.entry.unit else ""
    ax.set_xlabel(f"{res.entry.label or res.entry.field}{unit}")
    ax.set_ylabel("RMS rate error (rad/s)")
    ax.set_title(f"{res.scenario}: {res.entry.field}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_dir / name, dpi=90)
    plt.close(fig)
    return name
