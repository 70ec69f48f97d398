"""The paper's experiments on the committed scenarios: sec 4.1 disturbance, sec 4.2 double flip, the PID baseline,
determinism and the command line (sitl.eval.scenario.load_scenario + sitl.eval.offline.run_offline)."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from autopilot.params.vehicle_file import load_vehicle
from sitl.eval.campaign.config import load_campaign
from sitl.eval.campaign.run import CRITERIA, judge
from sitl.eval.offline import OfflineResult, run_offline
from sitl.eval.record import COL, COLUMNS
from sitl.eval.scenario import Scenario, load_scenario

from core_helpers import REPO, SCENARIOS

ISE_MAX = 0.8  # sec 4.1, eq 13 in the rad/s^2 reading
ZETA_RMS_RATIO_MAX = 0.5
PAPER_W_O_RAD_S = 200.0  # the issue's observer bandwidth
NO_LAG = {"peak": 0.3, "rms": 0.1, "end": 0.5, "settled": 0.1}
LAG = {"peak": 2.0, "rms": 0.5, "end": 1.0, "settled": 0.5, "altitude_lost_m": 1.0}
ROTATION_TOL_DEG = 1.0
FD_MARGIN_NM = 1e-3  # J dw/dt by a finite difference over one 2 ms step (the no-lag flip: 2e-14 N m off)
USED_BOUND_MIN = 0.1  # the flip's peak pitch torque, as a share of the rotor bound (0.35 measured)
PAPER_FLIP_DEG = 719.5  # 12.558 rad
ADRC_VS_PID_DISTURBANCE = 0.35
ADRC_VS_PID_INERTIA = 0.25
PID_NOMINAL_RMS_MAX = 0.1
PHANTOM_ZETA_MAX_NM = 0.05  # on a disturbance-free flip the ESO should see (almost) nothing
CLI_KEYS = {"peak_rate_error_rad_s", "rms_rate_error_rad_s", "attitude_error_deg_end", "attitude_error_deg_settled",
            "altitude_lost_m", "max_torque_nm", "torque_bound_nm", "ise"}
CONFIG_ERROR_EXIT = 2


@functools.cache
def scenario(name: str) -> Scenario:
    return load_scenario(SCENARIOS / f"{name}.yaml")


@functools.cache
def flown(name: str, controller: str = "adrc") -> OfflineResult:
    return run_offline(scenario(name), controller)


def with_eso(scn: Scenario, **adrc_changes) -> Scenario:
    adrc = dataclasses.replace(scn.controller.adrc, **adrc_changes)
    return dataclasses.replace(scn, controller=dataclasses.replace(scn.controller, adrc=adrc))


# --- sec 4.1: exogenous disturbance cancellation -------------------------------------------------------------

def test_sec41_disturbance_is_estimated_with_small_ise():
    m = flown("paper_disturbance").metrics
    assert scenario("paper_disturbance").spec.disturbance.units == "rad_s2"
    assert m.ise <= ISE_MAX
    assert m.zeta_rms_error_ratio < ZETA_RMS_RATIO_MAX


def test_sec41_disturbance_is_estimated_with_the_issues_200_rad_s_observer():
    scn = with_eso(scenario("paper_disturbance"), eso_bandwidth_rad_s=PAPER_W_O_RAD_S)
    result = run_offline(scn)
    assert result.metrics.ise != flown("paper_disturbance").metrics.ise  # the override took effect
    assert result.metrics.ise <= ISE_MAX
    assert result.metrics.zeta_rms_error_ratio < ZETA_RMS_RATIO_MAX


def test_sec41_paper_second_order_observer_meets_the_limits_at_400_rad_s():
    result = run_offline(with_eso(scenario("paper_disturbance"), eso_order=2, eso_bandwidth_rad_s=400.0))
    assert result.metrics.ise <= ISE_MAX
    assert result.metrics.zeta_rms_error_ratio < ZETA_RMS_RATIO_MAX


# --- sec 4.2: the double flip --------------------------------------------------------------------------------

def test_paper_flip_times_integrate_to_719_5_deg():
    spec = scenario("double_flip_no_lag").spec.maneuver.flip_spec()
    assert math.degrees(spec.total_angle_rad) == pytest.approx(PAPER_FLIP_DEG, abs=0.05)


def test_double_flip_without_lag_tracks_the_rate_and_attitude_closely():
    m = flown("double_flip_no_lag").metrics
    assert m.peak_rate_error_rad_s < NO_LAG["peak"]
    assert m.rms_rate_error_rad_s < NO_LAG["rms"]
    assert m.attitude_error_deg_end < NO_LAG["end"]
    assert m.attitude_error_deg_settled < NO_LAG["settled"]
    w_d_integral_deg = math.degrees(scenario("double_flip_no_lag").spec.maneuver.flip_spec().total_angle_rad)
    assert abs(m.rotation_deg - w_d_integral_deg) < ROTATION_TOL_DEG


def body_torque_nm(scn: Scenario, rec: np.ndarray) -> np.ndarray:
    """The torque the rotors gave the body over each step, from the plant's true motion (eq 6, J on the left):
    J dw/dt minus the true total disturbance zeta (-w x Jw, the rotors' gyroscopic torque, the external one).
    Without motor lag the rotors' spin-up reaction is zero, so this is their thrust and drag torque alone."""
    w = rec[:, [COL["wx"], COL["wy"], COL["wz"]]]
    zeta = rec[:, [COL["zx"], COL["zy"], COL["zz"]]]
    return np.array(scn.vehicle.inertia_kg_m2) * np.diff(w, axis=0) * scn.rate_hz - zeta[:-1]


def test_double_flip_without_lag_keeps_torque_within_the_rotor_bound():
    """The plant's side, not the law's: the torque the body got stays within what the rotors can give."""
    scn = scenario("double_flip_no_lag")
    rec = flown("double_flip_no_lag").record
    tau = body_torque_nm(scn, rec)
    bound = np.array(scn.vehicle.torque_bounds_nm())  # two rotors at full thrust, two off (rotor limits)
    assert np.max(np.abs(tau[:, 1])) > USED_BOUND_MIN * bound[1]  # the flip did lean on the rotors (35 %)
    assert np.all(np.abs(tau) <= bound + FD_MARGIN_NM), np.max(np.abs(tau) - bound, axis=0)
    # ... and it is the torque the allocator says it delivered (the record's td), so that column is the truth.
    delivered = rec[:-1, [COL["tdx"], COL["tdy"], COL["tdz"]]]
    assert np.max(np.abs(tau - delivered)) < FD_MARGIN_NM, np.max(np.abs(tau - delivered), axis=0)


@pytest.mark.parametrize("name", ["double_flip_lag_delay", "paper_double_flip"])
def test_double_flip_with_motor_lag_stays_within_the_lag_limits(name):
    m = flown(name).metrics
    assert m.peak_rate_error_rad_s < LAG["peak"]
    assert m.rms_rate_error_rad_s < LAG["rms"]
    assert m.attitude_error_deg_end < LAG["end"]
    assert m.attitude_error_deg_settled < LAG["settled"]
    assert m.altitude_lost_m <= LAG["altitude_lost_m"]


def committed(path: Path) -> Scenario:
    """A committed scenario file; a campaign's is its nominal scenario."""
    return load_campaign(path).scenario if "campaign" in yaml.safe_load(path.read_text()) else load_scenario(path)


def criteria(scn: Scenario) -> dict[str, float]:
    c = scn.spec.criteria
    return {name: getattr(c, name) for name in CRITERIA if getattr(c, name) is not None}


# The realistic profile's scenarios (today the campaign) are judged once the flight core holds up on it: that
# is issue 13's work, and its acceptance asserts them. Here: every scenario on the vehicles it already flies.
REALISTIC = load_vehicle(REPO / "config" / "vehicle.yaml")
JUDGED = sorted(p.stem for p in SCENARIOS.glob("*.yaml")
                if criteria(committed(p)) and committed(p).vehicle != REALISTIC)


@pytest.mark.parametrize("name", JUDGED)
def test_every_committed_scenario_with_criteria_passes_them_when_flown(name):
    """Judged as a campaign judges a run (sitl.eval.campaign.run.judge): each metric within its limit."""
    scn = committed(SCENARIOS / f"{name}.yaml")
    lim = criteria(scn)
    m = run_offline(scn, record=False).metrics.as_dict()
    assert judge(m, lim) == [], {n: (m[n], lim[n]) for n in lim}


ISSUE_METRICS = {"peak": "peak_rate_error_rad_s", "rms": "rms_rate_error_rad_s", "end": "attitude_error_deg_end",
                 "settled": "attitude_error_deg_settled"}


@pytest.mark.parametrize("name", ["double_flip_lag_delay", "paper_double_flip", "double_flip_no_lag"])
def test_committed_criteria_fail_a_flip_that_misses_an_issue_limit_or_a_tightened_one(name):
    """The scenario's own criteria are what campaigns judge by: a flight 1 % past one of the issue's limits
    (NO_LAG, LAG, the ones the tests above assert) fails them on that metric, and so does the flight as flown
    once a limit is set below what it achieved. A criterion loosened past the issue's limit, or one the
    judge ignores, fails here."""
    lim = criteria(scenario(name))
    m = flown(name).metrics.as_dict()
    assert judge(m, lim) == []
    issue = NO_LAG if name == "double_flip_no_lag" else LAG
    for key, metric in ISSUE_METRICS.items():
        assert judge({**m, metric: 1.01 * issue[key]}, lim) == [metric], (metric, lim)
    for metric, achieved in m.items():
        if metric in lim and achieved > 0.0:
            assert judge(m, {**lim, metric: 0.5 * achieved}) == [metric], (metric, achieved)


def test_disturbance_free_flip_gives_no_phantom_disturbance_estimate():
    rec = flown("double_flip_no_lag").record
    assert np.max(np.abs(rec[:, COL["zy"]])) < 1e-4  # the plant really has (almost) none
    assert np.max(np.abs(rec[:, COL["zhy"]])) < PHANTOM_ZETA_MAX_NM


# --- ADRC vs the PID baseline --------------------------------------------------------------------------------

def test_pid_baseline_flies_the_nominal_flip_well():
    assert flown("double_flip_no_lag", "pid").metrics.rms_rate_error_rad_s < PID_NOMINAL_RMS_MAX


@pytest.mark.parametrize("name, ratio", [("flip_disturbance_nm", ADRC_VS_PID_DISTURBANCE),
                                         ("flip_inertia_minus30", ADRC_VS_PID_INERTIA)])
def test_adrc_rejects_disturbance_and_model_error_far_better_than_pid(name, ratio):
    adrc = flown(name, "adrc").metrics.rms_rate_error_rad_s
    pid = flown(name, "pid").metrics.rms_rate_error_rad_s
    assert adrc <= ratio * pid


# --- determinism ---------------------------------------------------------------------------------------------

def noisy_flip_file(tmp_path, seed: int):
    path = tmp_path / f"noisy_flip_{seed}.yaml"
    path.write_text(f"""\
name: noisy_flip_{seed}
duration_s: 2.5
seed: {seed}
vehicle: {REPO / 'config' / 'vehicle_noisy.yaml'}
controller_config: {REPO / 'config' / 'controller.yaml'}
delay_steps: 1
start: {{airborne: true, altitude_m: 10.0}}
maneuver: {{kind: flip, start_s: 0.5, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283}}
""", encoding="utf-8")
    return path


@pytest.mark.parametrize("name", ["double_flip_lag_delay", "paper_disturbance"])
def test_same_scenario_and_seed_give_bit_identical_records(name):
    assert np.array_equal(run_offline(scenario(name)).record, flown(name).record)


def test_noisy_vehicle_is_reproducible_per_seed_and_differs_across_seeds(tmp_path):
    scn = load_scenario(noisy_flip_file(tmp_path, 7))
    assert scn.vehicle.noise.gyro_noise_rad_s > 0.0
    first, again = run_offline(scn).record, run_offline(load_scenario(noisy_flip_file(tmp_path, 7))).record
    assert np.array_equal(first, again)
    assert not np.array_equal(first, run_offline(scn, seed=8).record)
    assert not np.array_equal(first, run_offline(load_scenario(noisy_flip_file(tmp_path, 9))).record)


# --- the command line ----------------------------------------------------------------------------------------

def sitl(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "sitl", *args], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=120, check=False)


def test_cli_offline_json_prints_one_object_with_the_metrics():
    proc = sitl("offline", "--scenario", str(SCENARIOS / "double_flip_no_lag.yaml"), "--json")
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.strip()]
    assert len(lines) == 1
    out = json.loads(lines[0])
    assert CLI_KEYS <= out.keys()
    assert out["rms_rate_error_rad_s"] == pytest.approx(flown("double_flip_no_lag").metrics.rms_rate_error_rad_s,
                                                        rel=1e-12)


def test_cli_offline_record_writes_a_csv_with_the_documented_columns(tmp_path):
    out = tmp_path / "out.csv"
    proc = sitl("offline", "--scenario", str(SCENARIOS / "double_flip_no_lag.yaml"), "--json", "--record", str(out))
    assert proc.returncode == 0, proc.stderr
    lines = out.read_text(encoding="utf-8").splitlines()
    assert tuple(lines[0].split(",")) == COLUMNS
    assert len(lines) - 1 == len(flown("double_flip_no_lag").record)


FILES = f"vehicle: {REPO / 'config' / 'vehicle_ideal.yaml'}\ncontroller_config: {REPO / 'config' / 'controller.yaml'}\n"
BAD_SCENARIOS = {  # case: (file text, what the message must say after the file name)
    "unknown_key": ("name: bad\nduration_s: 1.0\nwobble: 3\n", "wobble: unknown key"),
    "out_of_range": ("name: bad\nduration_s: -1.0\n", "duration_s: -1.0 s is below the minimum"),
    "nested_out_of_range": ("name: bad\nmaneuver: {kind: flip, turns: 50}\n", "maneuver.turns: 50"),
    "missing_name": ("duration_s: 1.0\n", "name: missing required field"),
    "invalid_yaml": ("name: bad\nduration_s: [1.0\n", "invalid YAML"),
    "missing_vehicle_file": ("name: bad\nvehicle: nowhere.yaml\n", "vehicle: file not found"),
    "link_loss_out_of_range": ("name: bad\nlink: {loss: 1.5}\n", "link.loss: 1.5 is above the maximum 1.0"),
    "link_negative_jitter": ("name: bad\nlink: {jitter_ms: -2}\n", "link.jitter_ms: -2 ms is below the minimum 0.0 ms"),
    "link_unknown_key": ("name: bad\nlink: {jiter_ms: 2}\n", "link.jiter_ms: unknown key"),
    "flip_shorter_than_its_ramps": (
        "name: bad\n" + FILES + "maneuver: {kind: flip, turns: 0.1, ramp_up_s: 0.5, ramp_down_s: 0.5}\n",
        "maneuver: "),
}
@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_cli_rejects_a_bad_scenario_with_exit_2_naming_file_and_key(tmp_path, case):
    text, message = BAD_SCENARIOS[case]
    path = tmp_path / "scenario.yaml"
    path.write_text(text, encoding="utf-8")
    proc = sitl("offline", "--scenario", str(path), "--json")
    assert proc.returncode == CONFIG_ERROR_EXIT
    assert f"{path}: {message}" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
