"""Issue 14: every vehicle-dependent default comes from the vehicle file; a parameter the user set still wins."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from autopilot.params.defs import PARAM_DEFS
from autopilot.params.registry import ParamRegistry
from autopilot.params.vehicle_defaults import vehicle_defaults
from autopilot.params.vehicle_file import load_vehicle
from sitl.paths import CONFIG

import harness

PAPER = load_vehicle(CONFIG / "vehicle.yaml")


def test_the_paper_vehicle_s_hover_thrust_and_lag():
    """1.033 kg x 9.81 / (4 x 8e-6 x 1000^2 N) = 0.31668 of full collective; its rotors' 25 ms."""
    d = vehicle_defaults(PAPER)
    assert d["MPC_THR_HOVER"] == pytest.approx(0.31668, abs=1e-5)
    assert d["ADRC_MOTOR_TAU"] == 0.025


def test_rebased_defaults_move_untouched_values_and_keep_set_ones():
    reg = ParamRegistry(PARAM_DEFS)
    assert reg.set("ADRC_MOTOR_TAU", 0.03).ok
    assert reg.rebase_defaults({"MPC_THR_HOVER": 0.49, "ADRC_MOTOR_TAU": 0.05}) == []
    assert reg.get("MPC_THR_HOVER") == pytest.approx(0.49)
    assert reg.default_of("MPC_THR_HOVER") == reg.get("MPC_THR_HOVER")
    assert reg.get("ADRC_MOTOR_TAU") == pytest.approx(0.03)  # set by the user: kept
    assert set(reg.non_default()) == {"ADRC_MOTOR_TAU"}  # the new default is not saved as a change
    reg.reset_to_defaults()
    assert reg.get("ADRC_MOTOR_TAU") == pytest.approx(0.05) and reg.get("MPC_THR_HOVER") == pytest.approx(0.49)


def test_a_default_outside_the_parameter_s_range_is_refused_with_the_reason():
    reg = ParamRegistry(PARAM_DEFS)
    before = reg.get("MPC_THR_HOVER")
    refused = reg.rebase_defaults({"MPC_THR_HOVER": 0.95, "NO_SUCH_PARAM": 1.0})
    assert len(refused) == 2 and "MPC_THR_HOVER" in refused[0] and "kept" in refused[0], refused
    assert "unknown" in refused[1]
    assert reg.get("MPC_THR_HOVER") == before == reg.default_of("MPC_THR_HOVER")


def _read(g: harness.Gcs, name: str) -> float:
    g.conn.mav.param_request_read_send(1, 1, name.encode(), -1)
    return float(g.recv("PARAM_VALUE", cond=lambda m: m.param_id == name).param_value)


def test_the_daemon_takes_its_defaults_from_the_vehicle_file_and_the_parameter_file_wins(tmp_path: Path):
    """A 1.5 kg vehicle with 50 ms rotors: MPC_THR_HOVER 1.5 x 9.81 / 32 = 0.4598, ADRC_MOTOR_TAU 0.05 over
    the parameter protocol; a params.yaml that sets MPC_THR_HOVER keeps its value."""
    heavy = dataclasses.replace(PAPER, mass_kg=1.5, motor_time_constant_s=0.05)
    vehicle_file = tmp_path / "heavy.yaml"
    data = yaml.safe_load((CONFIG / "vehicle.yaml").read_text())
    data.update(mass_kg=heavy.mass_kg, motor_time_constant_s=heavy.motor_time_constant_s)
    vehicle_file.write_text(yaml.safe_dump(data))
    log_dir = tmp_path / "daemon_logs"
    log_dir.mkdir()
    with harness.stack(tmp_path, daemon_extra=["--vehicle", str(vehicle_file)], log_dir=log_dir) as s:
        s.gcs.wait_vehicle()
        assert _read(s.gcs, "MPC_THR_HOVER") == pytest.approx(0.45984, abs=1e-4)
        assert _read(s.gcs, "ADRC_MOTOR_TAU") == pytest.approx(0.05)
    (log_dir / "params.yaml").write_text("MPC_THR_HOVER: 0.4\n")
    (tmp_path / "again").mkdir()
    with harness.stack(tmp_path / "again", daemon_extra=["--vehicle", str(vehicle_file)], log_dir=log_dir) as s:
        s.gcs.wait_vehicle()
        assert _read(s.gcs, "MPC_THR_HOVER") == pytest.approx(0.4)
        assert _read(s.gcs, "ADRC_MOTOR_TAU") == pytest.approx(0.05)
