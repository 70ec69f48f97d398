"""report.md for the evaluation matrix: headline, acceptance, where ADRC does not win, one table per metric.

Everything in the text is computed from the runs: the verdicts and the list
of losses are read off the numbers, so a change in a controller changes the
report rather than contradicting it. The first controller of the matrix is
the one under test; ratio columns divide it by each of the others.
"""

from __future__ import annotations

import math
from datetime import UTC, datetime
from pathlib import Path

from sitl.eval.matrix import MatrixResult
from sitl.eval.sweep import section as sweep_section
from sitl.paths import REPO

METRICS = (  # key, title, short name, unit, tie floor (values both below it are a draw)
    ("peak_rate_error_rad_s", "Peak rate error |w - w_d| over the maneuver", "peak rate error", "rad/s", 1e-3),
    ("rms_rate_error_rad_s", "RMS rate error over the maneuver", "RMS rate error", "rad/s", 1e-3),
    ("attitude_error_deg_end", "Attitude error vs q_d at the end of the rotation (T4)", "attitude error at T4",
     "deg", 0.01),
    ("attitude_error_deg_settled", "Attitude error vs q_d settled (T4 + 0.9 s)", "settled attitude error",
     "deg", 0.01),
    ("altitude_lost_m", "Altitude lost from the start of the rotation (T1) to the lowest point until T4 + 1 s",
     "altitude lost", "m", 0.005),
    ("saturation_time_s", "Time the law's torque sits at the rotor bound", "time at torque bound", "s", 0.0021),
    ("ise", "ISE, eq 13 (observer error; scenario's units reading)", "ISE", "", 0.0),
)
JUDGED = tuple(m for m in METRICS if m[0] != "ise")  # PID has no observer: its ISE is just the integral of zeta^2


def _num(x: float) -> str:
    if not math.isfinite(x):
        return "nan"
    return "0" if x == 0.0 else f"{x:.3g}"


def _ratio(a: float, b: float, floor: float = 0.0) -> str:
    if not (math.isfinite(a) and math.isfinite(b)) or b <= 0.0 or max(a, b) <= floor:
        return "-"
    return f"{a / b:.2f}"


def metric_table(res: MatrixResult, key: str, floor: float = 0.0) -> list[str]:
    """Rows = scenarios; a column per controller, then first / each other (ISE: observers only)."""
    ctrls = [c for c in res.controllers if key != "ise" or c.kind == "adrc"]
    first, others = ctrls[0], ctrls[1:]
    cols = [c.name for c in ctrls] + [f"{first.name}/{o.name}" for o in others]
    lines = ["| scenario | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for scn, label in res.labels.items():
        vals = [res.metric(scn, c.name, key) for c in ctrls]
        ratios = [_ratio(vals[0], res.metric(scn, o.name, key), floor) for o in others]
        lines.append("| " + " | ".join([label, *(_num(v) for v in vals), *ratios]) + " |")
    return lines


def losses(res: MatrixResult, other: str) -> list[str]:
    """Every (scenario, metric) where the first controller is not better than ``other``."""
    first = res.controllers[0].name
    out = []
    for scn, label in res.labels.items():
        for key, _, short, unit, floor in JUDGED:
            a, b = res.metric(scn, first, key), res.metric(scn, other, key)
            if max(a, b) <= floor:
                continue  # both negligible: a draw, not a loss
            if a >= b:
                out.append(f"{label}: {short} {_num(a)} vs {_num(b)} {unit} (ratio {_ratio(a, b)})")
    return out


def acceptance_lines(res: MatrixResult) -> list[str]:
    ref = res.matrix.reference
    first = res.controllers[0].name
    lines = []
    for acc in res.matrix.acceptance:
        if (acc.scenario, first) not in res.cells:
            lines.append(f"- {acc.scenario}: not in the matrix")
            continue
        a = res.metric(acc.scenario, first, "rms_rate_error_rad_s")
        b = res.metric(acc.scenario, ref, "rms_rate_error_rad_s")
        ratio = a / b if b > 0 else math.inf
        verdict = "met" if ratio <= acc.max_ratio else "NOT MET"
        lines.append(f"- {res.labels[acc.scenario]}: {first} RMS {_num(a)} rad/s vs {ref} {_num(b)} rad/s, "
                     f"ratio {ratio:.3f} (target <= {acc.max_ratio:g}): **{verdict}**")
    return lines


def verdicts(res: MatrixResult, other: str, metric: str = "rms_rate_error_rad_s") -> list[str]:
    """Scenarios grouped by the ratio first / other: clearly better, within 10 %, worse."""
    first = res.controllers[0].name
    groups: dict[str, list[str]] = {"better than": [], "within 10 % of": [], "worse than": []}
    for scn, label in res.labels.items():
        a, b = res.metric(scn, first, metric), res.metric(scn, other, metric)
        r = a / b if b > 0 else math.inf
        key = "better than" if r < 0.9 else "worse than" if r > 1.1 else "within 10 % of"
        groups[key].append(f"{label} ({r:.2f})")
    return [f"- {first} {k} `{other}`: " + ("; ".join(v) if v else "none") for k, v in groups.items()]


def _wins(res: MatrixResult, other: str) -> tuple[int, int]:
    first = res.controllers[0].name
    rows = [(res.metric(s, first, "rms_rate_error_rad_s"), res.metric(s, other, "rms_rate_error_rad_s"))
            for s in res.labels]
    return sum(1 for a, b in rows if a < b), len(rows)


def render(res: MatrixResult, figures: list[str], matrix_path: Path) -> str:
    first = res.controllers[0]
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    rate = next(iter(res.cells.values())).result.rate_hz
    try:  # repo-relative, so a committed report names no machine's paths
        matrix_path = matrix_path.resolve().relative_to(REPO)
    except ValueError:
        pass
    out = [f"# Evaluation: {first.label or first.name} against the PID baselines", "",
           f"`python -m sitl evaluate --matrix {matrix_path}` ({stamp}); in-process closed loop "
           f"(sitl/eval/offline.py) at {rate:g} Hz, one deterministic run per cell.", "",
           "Controllers:", ""]
    out += [f"- `{c.name}`: {c.label or c.kind}" for c in res.controllers]
    out += ["", "The high-gain PID is a second baseline, not a tuned design: it shows how much of the gap a "
            "hotter rate loop closes, and what it costs elsewhere (noise, lag).", "",
            "## Headline: RMS rate error (rad/s)", ""]
    out += metric_table(res, "rms_rate_error_rad_s", 1e-3)
    out += ["", "## Acceptance (RMS rate error ratio)", ""] + acceptance_lines(res)
    out += ["", f"## Where {first.name} does not win", ""]
    for other in res.controllers[1:]:
        won, total = _wins(res, other.name)
        out.append(f"Against `{other.name}` {first.name} has the lower RMS rate error in {won} of {total} "
                   "scenarios. By RMS rate error ratio:")
        out.append("")
        out += verdicts(res, other.name)
        out += ["", "Every scenario and metric where it is not better (equal counts as not better):", ""]
        out += [f"- {line}" for line in losses(res, other.name)] or ["- none"]
        out.append("")
    out += ["Ties where both values are negligible (below 1e-3 rad/s, 0.01 deg, 5 mm, one sample at the bound) "
            "are not listed. ISE is left out of this comparison: the PID has no observer.", ""]
    for key, title, _, unit, floor in METRICS:
        out += [f"## {title}" + (f" ({unit})" if unit else ""), ""] + metric_table(res, key, floor) + [""]
    out += ["ISE is shown for the observer-based controllers only (a PID has no zeta^). In the model-error "
            "rows the ESO rightly estimates the torque the wrong inertia leaves unexplained, which the "
            "plant's zeta (eq 6) does not contain, so the ISE there measures the model error, not the "
            "observer; with sensor noise it is dominated by the noise in w^.", ""]
    if res.sweeps:
        out += ["## Sweeps", "", "Each point is one run per controller with one field of the plant's vehicle set; "
                "the controllers keep the scenario's model and today's defaults.", ""] + sweep_section(res.sweeps)
    paper_figures = [f for f in figures if not f.startswith("sweep_")]
    if paper_figures:
        out += ["## Figures", ""] + [f"![{f}]({f})" for f in paper_figures] + [""]
    return "\n".join(out)


def write_report(path: Path, res: MatrixResult, figures: list[str], matrix_path: Path) -> Path:
    path.write_text(render(res, figures, matrix_path), encoding="utf-8")
    return path
