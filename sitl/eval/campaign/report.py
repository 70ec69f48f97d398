"""Text summaries of a campaign: success rate with a 95 % Wilson interval, percentiles, worst seeds.

Pure string building from the JSONL rows (sitl/eval/campaign/run.py); the CLI prints
the result and writes it next to the rows as summary.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from sitl.eval.campaign.run import CRITERIA, severity
from sitl.eval.campaign.stats import spreads, wilson_interval

SPREAD_METRICS = (*CRITERIA, "saturation_time_s", "max_torque_nm", "rotation_deg")
UNITS = {"peak_rate_error_rad_s": "rad/s", "rms_rate_error_rad_s": "rad/s", "attitude_error_deg_end": "deg",
         "attitude_error_deg_settled": "deg", "altitude_lost_m": "m", "saturation_time_s": "s",
         "max_torque_nm": "N m", "rotation_deg": "deg"}
PARAM_SHORT = (("mass_kg", "m", "{:.3f} kg"), ("jyy", "Jyy", "{:.5f}"), ("motor_time_constant_s", "tau_m", "{:.4f} s"),
               ("thrust_coef_n_s2", "k_f", "{:.3g}"), ("disturbance_amplitude", "A", "{:.3f}"),
               ("vibration_scale", "vibration x", "{:.2f}"), ("noise_scale", "noise x", "{:.2f}"),
               ("battery_charge", "charge", "{:.2f}"), ("esc_telemetry", "ESC telemetry", "{:.0f}"))


def _pct(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{100.0 * x:.2f} %"


def success_line(controller: str, rows: Sequence[dict[str, Any]]) -> str:
    ok = sum(1 for r in rows if r["passed"])
    p = wilson_interval(ok, len(rows))
    return (f"{controller:<6} success {ok}/{len(rows)} = {_pct(p.rate)}  "
            f"(95 % Wilson CI {_pct(p.low)} .. {_pct(p.high)})")


def failure_counts(rows: Sequence[dict[str, Any]]) -> str:
    counts: dict[str, int] = {}
    for r in rows:
        for name in r["failed"]:
            counts[name] = counts.get(name, 0) + 1
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1])) or "none"


def percentile_table(rows: Sequence[dict[str, Any]], lim: dict[str, float]) -> list[str]:
    ok_rows = [r["metrics"] for r in rows if r["metrics"]]
    lines = ["| metric | p50 | p90 | p99 | max | limit |", "|---|---:|---:|---:|---:|---:|"]
    for s in spreads(ok_rows, SPREAD_METRICS):
        limit = lim.get(s.name)
        lines.append(f"| {s.name} ({UNITS.get(s.name, '')}) | {s.p50:.4g} | {s.p90:.4g} | {s.p99:.4g} | "
                     f"{s.max:.4g} | {'' if limit is None else f'{limit:g}'} |")
    return lines


def worst_runs(rows: Sequence[dict[str, Any]], lim: dict[str, float], n: int = 5) -> list[dict[str, Any]]:
    return sorted(rows, key=lambda r: (-severity(r, lim), r["index"]))[:n]


def _params(p: dict[str, float]) -> str:
    return ", ".join(f"{label} {fmt.format(p[k])}" for k, label, fmt in PARAM_SHORT if k in p)


def worst_table(rows: Sequence[dict[str, Any]], lim: dict[str, float], n: int = 5) -> list[str]:
    lines = ["| run | seed | worst metric/limit | failed | plant |", "|---:|---:|---:|---|---|"]
    for r in worst_runs(rows, lim, n):
        failed = ", ".join(r["failed"]) or "-"
        lines.append(f"| {r['index']} | {r['seed']} | {severity(r, lim):.3g} | {failed} | "
                     f"{r.get('error') or _params(r.get('params', {}))} |")
    return lines


def summary(title: str, by_controller: dict[str, list[dict[str, Any]]], lim: dict[str, float],
            replay_hint: str, timing: str) -> str:
    out = [f"# {title}", "", timing, "", "Criteria: " + ", ".join(f"{k} <= {v:g}" for k, v in lim.items()), ""]
    for ctrl, rows in by_controller.items():
        out.append("    " + success_line(ctrl, rows))
    out.append("")
    for ctrl, rows in by_controller.items():
        out += [f"## {ctrl}: {len(rows)} runs", "", f"Failures by criterion: {failure_counts(rows)}", ""]
        out += percentile_table(rows, lim)
        out += ["", f"Worst runs ({ctrl}), for replay:", ""]
        out += worst_table(rows, lim)
        out.append("")
    out += [f"Replay one run (writes its flight record): `{replay_hint}`", ""]
    return "\n".join(out)
