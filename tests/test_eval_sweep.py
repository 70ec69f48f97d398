"""Sweeps of the evaluation (sitl/eval/sweep.py, flown by sitl/eval/evaluate.py): one plant vehicle field stepped
through values from the matrix file, validated as the vehicle file is, each point flown by ADRC and the PID and
shown in report.md as a table and a figure; the committed matrix sweeps what the issue asks."""

from __future__ import annotations

import pytest

from autopilot.config.schema import ConfigError
from autopilot.params.vehicle_file import load_vehicle
from sitl import cli
from sitl.eval.evaluate import run_sweeps
from sitl.eval.matrix import load_matrix
from sitl.eval.offline import run_offline
from sitl.eval.scenario import load_scenario
from sitl.eval.sweep import plant_at, table, vehicle_with

from core_helpers import REPO

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
IDEAL = REPO / "config" / "vehicle_ideal.yaml"
HOVER = f"""vehicle: {IDEAL}
controller_config: {REPO / 'config' / 'controller_ideal.yaml'}
name: short_hover_nm
duration_s: 1.0
motor_lag: false
start: {{airborne: true, altitude_m: 10.0}}
disturbance: {{kind: paper_eq12, axis: y, amplitude: 1.5, units: n_m, t_start_s: 0.0}}
maneuver: {{kind: hover}}
"""
NOISY_GYRO_RAD_S = 0.05
MATRIX = f"""controllers:
  - {{name: adrc, kind: adrc}}
  - {{name: pid, kind: pid}}
scenarios:
  - {{file: hover.yaml}}
sweeps:
  - name: gyro
    label: gyro white noise
    scenario: hover.yaml
    field: noise.gyro_noise_rad_s
    unit: rad/s
    values: [0.0, {NOISY_GYRO_RAD_S}]
    extra:
      - {{label: noisy accelerometer, field: noise.accel_noise_m_s2, value: 0.5}}
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "hover.yaml").write_text(HOVER, encoding="utf-8")
    (d / "matrix.yaml").write_text(MATRIX, encoding="utf-8")
    out = d / "out"
    assert cli.main(["evaluate", "--matrix", str(d / "matrix.yaml"), "--out", str(out)]) == 0
    return d, out


def test_a_sweep_writes_a_table_of_both_controllers_and_a_figure(swept):
    _, out = swept
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "### RMS rate error against gyro white noise" in text
    assert "| noise.gyro_noise_rad_s (rad/s) | adrc RMS (rad/s) | pid RMS (rad/s) | adrc/pid |" in text
    for label in ("| 0 |", f"| {NOISY_GYRO_RAD_S:g} |", "| noisy accelerometer |"):
        assert label in text
    data = (out / "sweep_gyro.png").read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 10_000
    assert "](sweep_gyro.png)" in text


def rms_column(text: str, label: str) -> list[float]:
    row = next(line for line in text.splitlines() if line.startswith(f"| {label} |"))
    return [float(x) for x in row.strip("|").split("|")[1:3]]


def test_gyro_noise_in_the_plant_raises_both_controllers_rate_error(swept):
    text = (swept[1] / "report.md").read_text(encoding="utf-8")
    clean, noisy = rms_column(text, "0"), rms_column(text, f"{NOISY_GYRO_RAD_S:g}")
    assert all(n > c for n, c in zip(noisy, clean)), (clean, noisy)


def test_vehicle_with_sets_one_nested_field_through_the_vehicle_files_schema():
    v = load_vehicle(IDEAL)
    assert vehicle_with(v, "noise.gyro_noise_rad_s", 0.02).noise.gyro_noise_rad_s == 0.02
    assert vehicle_with(v, "motor.current_max_a", 5.0).motor.current_max_a == 5.0
    real = load_vehicle(IDEAL.parent / "vehicle.yaml")  # a pack needs a motor and a capacity: the realistic one
    assert vehicle_with(real, "battery.cells", 6.0).battery.cells == 6  # an integer field stays one
    assert vehicle_with(v, "motor.esc_brake", 1.0).motor.esc_brake is True  # a switch: 0 off, 1 on
    assert vehicle_with(v, "mass_kg", 1.2).mass_kg == 1.2
    assert vehicle_with(v, "noise.gyro_noise_rad_s", 0.02).motor == v.motor  # nothing else moves


@pytest.mark.parametrize("path, value, message", [
    ("noise.gyro_noize_rad_s", 0.1, "not a field"),
    ("nois.gyro_noise_rad_s", 0.1, "not a section"),
    ("noise", 0.1, "not a field"),
    ("noise.gyro_noise_rad_s", 2.0, "noise.gyro_noise_rad_s: 2.0 rad/s is above the maximum 1.0"),
    ("battery.cells", 4.5, "battery.cells: expected an integer"),
])
def test_vehicle_with_refuses_what_the_vehicle_file_would(path, value, message):
    with pytest.raises(ConfigError, match=message):
        vehicle_with(load_vehicle(IDEAL), path, value)


def test_a_sweep_changes_the_plant_and_leaves_the_controllers_model(tmp_path):
    (tmp_path / "hover.yaml").write_text(HOVER, encoding="utf-8")
    scn = load_scenario(tmp_path / "hover.yaml")
    at = plant_at(scn, "mass_kg", 1.2)
    assert at.vehicle.mass_kg == 1.2 and at.model == scn.model and at.spec == scn.spec


@pytest.mark.parametrize("change, message", [
    ("controllers: [adrc, lqr]", "sweeps.gyro: controller 'lqr' is not one of adrc, pid"),
    ("values: [0.0, 5.0]", "sweeps.gyro: point 5: noise.gyro_noise_rad_s: 5.0 rad/s is above the maximum"),
    ("field: noise.wobble", "sweeps.gyro: point 0: noise.wobble: not a field"),
])
def test_a_bad_sweep_fails_at_load_naming_the_file_and_the_sweep(tmp_path, change, message):
    (tmp_path / "hover.yaml").write_text(HOVER, encoding="utf-8")
    key = change.split(":")[0]
    lines = [line for line in MATRIX.splitlines() if not line.startswith(f"    {key}:")]  # the sweep's own key
    text = "\n".join(lines) + f"\n    {change}\n"
    (tmp_path / "matrix.yaml").write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=f"{tmp_path / 'matrix.yaml'}: {message}"):
        load_matrix(tmp_path / "matrix.yaml")


def test_the_committed_matrix_has_the_realistic_rows_and_the_issues_sweeps():
    matrix, base = load_matrix(REPO / "config" / "matrix.yaml")
    realistic = [load_scenario(base / s.file) for s in matrix.scenarios if "realistic" in s.file]
    assert {s.spec.name for s in realistic} >= {"paper_double_flip_realistic", "flip_disturbance_nm_realistic"}
    assert all(s.vehicle == load_vehicle(REPO / "config" / "vehicle.yaml") for s in realistic)
    sweeps = {s.name: s for s in matrix.sweeps}
    gyro, motor = sweeps["gyro_noise"], sweeps["motor_current"]
    assert gyro.field == "noise.gyro_noise_rad_s" and (min(gyro.values), max(gyro.values)) == (0.0, 0.1)
    assert motor.field == "motor.current_max_a" and (min(motor.values), max(motor.values)) == (5.0, 40.0)
    assert [(p.field, p.value) for p in motor.extra] == [("motor.current_max_a", 200.0)]  # no torque limit
    for s in (gyro, motor):
        assert s.controllers == ("adrc", "pid") and "realistic" in s.scenario


def test_a_sweep_over_several_seeds_reports_their_median_and_range(tmp_path):
    """A chaotic flight judged on one seed says little: with ``seeds`` each point is flown once per seed,
    the table shows the median and the min-max, and the figure its error bars."""
    (tmp_path / "hover.yaml").write_text(HOVER, encoding="utf-8")
    seeded = MATRIX.replace("    values: [0.0, 0.05]", "    values: [0.05]\n    seeds: [1, 2]")
    (tmp_path / "matrix.yaml").write_text(seeded, encoding="utf-8")
    matrix, base = load_matrix(tmp_path / "matrix.yaml")
    (res,) = run_sweeps(matrix, base)
    row = res.rows[0]
    each = [run_offline(plant_at(load_scenario(tmp_path / "hover.yaml"), "noise.gyro_noise_rad_s", 0.05), "adrc",
                        seed=s).metrics.rms_rate_error_rad_s for s in (1, 2)]
    assert [r.metrics.rms_rate_error_rad_s for r in row.results["adrc"]] == each and each[0] != each[1]
    assert row.median("adrc", "rms_rate_error_rad_s") == pytest.approx(sum(each) / 2)
    lines = table(res)
    assert "adrc median RMS (min-max) (rad/s)" in lines[0]
    assert f"({min(each):.3g}-{max(each):.3g})" in lines[2]
