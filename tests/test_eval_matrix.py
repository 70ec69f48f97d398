"""The evaluation matrix (sitl/eval/evaluate.py, report.py, figures.py): a 2 x 2 matrix writes report.md with the
ratio column and honest loss list, and the paper's figures as PNGs; the committed matrix covers the issue."""

from __future__ import annotations

import dataclasses

import pytest

from autopilot.config.schema import ConfigError
from sitl import cli
from sitl.eval.evaluate import run_matrix
from sitl.eval.matrix import Cell, ControllerEntry, configured, load_matrix
from sitl.eval.report import losses, render
from sitl.eval.scenario import load_scenario

from core_helpers import REPO

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FILES = (f"vehicle: {REPO / 'config' / 'vehicle_ideal.yaml'}\n"
         f"controller_config: {REPO / 'config' / 'controller_ideal.yaml'}\n")
HOVER = FILES + """name: short_hover_nm
duration_s: 1.0
motor_lag: false
start: {airborne: true, altitude_m: 10.0}
disturbance: {kind: paper_eq12, axis: y, amplitude: 1.5, units: n_m, t_start_s: 0.0}
maneuver: {kind: hover}
"""
FLIP = FILES + """name: short_flip
duration_s: 2.2
motor_lag: false
start: {airborne: true, altitude_m: 10.0}
disturbance: {kind: paper_eq12, axis: y, amplitude: 1.5, units: n_m}
maneuver: {kind: flip, start_s: 0.1, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283}
"""
MATRIX = """reference: pid
controllers:
  - {name: adrc, kind: adrc, label: ADRC}
  - {name: pid, kind: pid, label: PID baseline}
scenarios:
  - {file: hover.yaml, label: short hover}
  - {file: flip.yaml, label: short flip}
figures: {disturbance: hover.yaml, flip: flip.yaml}
acceptance:
  - {scenario: short_flip, max_ratio: 0.35}
"""


@pytest.fixture(scope="module")
def small_matrix(tmp_path_factory):
    d = tmp_path_factory.mktemp("matrix")
    (d / "hover.yaml").write_text(HOVER, encoding="utf-8")
    (d / "flip.yaml").write_text(FLIP, encoding="utf-8")
    (d / "matrix.yaml").write_text(MATRIX, encoding="utf-8")
    out = d / "out"
    assert cli.main(["evaluate", "--matrix", str(d / "matrix.yaml"), "--out", str(out)]) == 0
    return d, out


def test_two_by_two_matrix_writes_a_report_with_the_ratio_column(small_matrix):
    _, out = small_matrix
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "| scenario | adrc | pid | adrc/pid |" in text
    for title in ("Peak rate error", "RMS rate error", "Attitude error vs q_d at the end", "settled",
                  "Altitude lost", "torque sits at the rotor bound", "ISE"):
        assert title in text
    assert "| short hover |" in text and "| short flip |" in text
    assert "## Where adrc does not win" in text
    assert "ratio" in text and "(target <= 0.35): **met**" in text


def test_two_by_two_matrix_draws_the_papers_figures_as_png(small_matrix):
    _, out = small_matrix
    for name in ("fig2_disturbance_estimate.png", "fig3_flip_rate_tracking.png", "fig4_flip_states.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, name
        assert f"]({name})" in (out / "report.md").read_text(encoding="utf-8")


def test_report_lists_every_metric_where_adrc_is_not_better(small_matrix):
    d, _ = small_matrix
    matrix, base = load_matrix(d / "matrix.yaml")
    res = run_matrix(matrix, base)
    lost = losses(res, "pid")
    for scn in res.labels:
        for key in ("rms_rate_error_rad_s", "peak_rate_error_rad_s"):
            a, b = res.metric(scn, "adrc", key), res.metric(scn, "pid", key)
            listed = any(line.startswith(res.labels[scn]) and ("rate error" in line) for line in lost)
            if a >= b and max(a, b) > 1e-3:
                assert listed
    # a PID with no rate error at all must put ADRC's loss in the report
    for key, cell in list(res.cells.items()):
        if key[1] == "pid":
            perfect = dataclasses.replace(cell.result.metrics, rms_rate_error_rad_s=0.0)
            res.cells[key] = Cell(cell.scenario, cell.controller, dataclasses.replace(cell.result, metrics=perfect))
    text = render(res, [], d / "matrix.yaml")
    assert "- short flip: RMS rate error" in text and "adrc worse than `pid`: short hover" in text


def test_controller_overrides_change_only_the_pid_gains():
    scn = load_scenario(REPO / "config" / "scenarios" / "double_flip_no_lag.yaml")
    hot = configured(scn, ControllerEntry("pid_hot", "pid", "", (160.0, 160.0, 30.0), (200.0, 200.0, 50.0)))
    assert hot.controller.pid.p_1_s == (160.0, 160.0, 30.0) and hot.controller.pid.i_1_s2 == (200.0, 200.0, 50.0)
    assert hot.controller.adrc == scn.controller.adrc and hot.vehicle is scn.vehicle
    assert configured(scn, ControllerEntry("adrc", "adrc")) is scn


def test_committed_matrix_covers_the_issues_scenarios_and_baselines():
    matrix, base = load_matrix(REPO / "config" / "matrix.yaml")
    names = {load_scenario(base / s.file).spec.name for s in matrix.scenarios}
    assert {"paper_double_flip", "paper_disturbance", "hover_disturbance_nm", "flip_disturbance_nm",
            "flip_inertia_minus30", "flip_inertia_plus30", "double_flip_lag_delay", "double_flip_noisy",
            "triple_flip", "roll_flip", "back_flip"} <= names
    hot = next(c for c in matrix.controllers if c.name == "pid_hot")
    assert hot.pid_p_1_s[:2] == (160.0, 160.0) and hot.pid_i_1_s2[:2] == (200.0, 200.0)
    assert "160" in hot.label and "200" in hot.label
    assert {(a.scenario, a.max_ratio) for a in matrix.acceptance} == {("flip_disturbance_nm", 0.35),
                                                                       ("flip_inertia_minus30", 0.25)}


def test_a_matrix_with_an_unknown_reference_is_rejected(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("reference: lqr\ncontrollers: [{name: adrc, kind: adrc}]\nscenarios: []\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="reference"):
        load_matrix(path)
