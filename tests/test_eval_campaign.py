"""Monte Carlo campaigns (sitl/campaign*.py): randomisation from a seed, judging by criteria, determinism,
resumption after an interruption or a kill, the local pool, replay and the command line."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from autopilot.config.schema import ConfigError
from autopilot.params.vehicle_file import load_vehicle
from sitl import cli
from sitl.eval.campaign.config import CampaignRanges, load_campaign, randomise, run_seed
from sitl.eval.campaign.pool import make_pool_backend
from sitl.eval.campaign.run import ResultStore, Task, judge, plan, run_campaign, run_task, with_criteria
from sitl.eval.offline import run_offline
from sitl.eval.scenario import load_scenario

from core_helpers import REPO, SCENARIOS

CAMPAIGN = SCENARIOS / "campaign_double_flip.yaml"
ONE_WORKER = make_pool_backend(1)


@pytest.fixture(scope="module")
def cs():
    return load_campaign(CAMPAIGN)


def jsonl_rows(path):
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


# --- configuration and randomisation -------------------------------------------------------------------------

def test_committed_campaign_scenario_is_a_lagged_double_flip_on_the_realistic_vehicle_with_criteria(cs):
    scn, r = cs.scenario, cs.ranges
    assert scn.spec.maneuver.kind == "flip" and scn.spec.maneuver.turns == 2
    assert scn.vehicle == load_vehicle(REPO / "config" / "vehicle.yaml") and scn.model == scn.vehicle
    assert cs.noise == scn.vehicle.noise and cs.noise.gyro_noise_rad_s > 0.0 and scn.spec.motor_lag
    assert (r.mass_scale, r.inertia_scale, r.motor_time_constant_s) == ((0.9, 1.1), (0.8, 1.2), (0.015, 0.050))
    assert r.tilt_deg == 0.5 and 0.0 < r.esc_telemetry_probability < 1.0
    c = scn.spec.criteria
    assert None not in (c.peak_rate_error_rad_s, c.rms_rate_error_rad_s, c.attitude_error_deg_end,
                        c.attitude_error_deg_settled, c.altitude_lost_m)


def test_campaign_section_does_not_change_how_the_rest_of_the_scenario_loads(cs, tmp_path):
    text = CAMPAIGN.read_text(encoding="utf-8").split("\ncampaign:")[0]
    text = text.replace("vehicle: ../vehicle.yaml", f"vehicle: {REPO / 'config' / 'vehicle.yaml'}")
    plain = tmp_path / "plain.yaml"
    plain.write_text(text + f"\ncontroller_config: {REPO / 'config' / 'controller.yaml'}\n", encoding="utf-8")
    ref = load_scenario(plain)
    assert (cs.scenario.spec, cs.scenario.vehicle, cs.scenario.model, cs.scenario.controller) == (
        dataclasses.replace(ref.spec, vehicle="../vehicle.yaml", controller_config="../controller.yaml"),
        ref.vehicle, ref.model, ref.controller)


def test_a_bad_campaign_section_names_the_file_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(CAMPAIGN.read_text(encoding="utf-8").replace("tilt_deg: 0.5", "tilt_deg: 0.5\n  wobble: 2"),
                   encoding="utf-8")
    with pytest.raises(ConfigError, match=f"{bad}: campaign.wobble: unknown key"):
        load_campaign(bad)


def test_scenario_without_campaign_section_gets_the_cli_defaults():
    cs = load_campaign(SCENARIOS / "paper_double_flip.yaml")
    assert cs.ranges == CampaignRanges()
    assert cs.noise.gyro_noise_rad_s > 0.0  # noise on by default: vehicle_noisy.yaml levels


def test_randomised_plant_stays_in_the_ranges_and_the_controller_model_stays_nominal(cs):
    nominal = cs.scenario.vehicle
    for i in range(50):
        scn, p = randomise(cs, run_seed(1, i))
        assert 0.9 <= p["mass_kg"] / nominal.mass_kg <= 1.1
        assert all(0.8 <= j / j0 <= 1.2 for j, j0 in zip(scn.vehicle.inertia_kg_m2, nominal.inertia_kg_m2))
        assert 0.015 <= scn.vehicle.motor_time_constant_s <= 0.050
        assert abs(p["roll0_deg"]) <= 0.5 and abs(p["pitch0_deg"]) <= 0.5
        assert scn.model is cs.scenario.model
    assert randomise(cs, 5)[1] == randomise(cs, 5)[1]
    assert randomise(cs, 5)[1] != randomise(cs, 6)[1]


def test_run_seeds_depend_on_campaign_seed_and_index_only():
    assert run_seed(1, 7) == run_seed(1, 7)
    assert len({run_seed(1, i) for i in range(1000)}) == 1000
    assert run_seed(2, 7) != run_seed(1, 7)
    tasks = plan(3, ("adrc", "pid"), 1)
    assert [t.key[:2] for t in tasks] == [("adrc", 0), ("pid", 0), ("adrc", 1), ("pid", 1), ("adrc", 2), ("pid", 2)]
    assert tasks[0].seed == tasks[1].seed  # both controllers fly the same vehicle


def test_judge_fails_a_metric_above_its_limit_and_any_non_finite_metric():
    lim = {"rms_rate_error_rad_s": 0.5, "altitude_lost_m": 1.0}
    assert judge({"rms_rate_error_rad_s": 0.5, "altitude_lost_m": 0.0}, lim) == []
    assert judge({"rms_rate_error_rad_s": 0.51, "altitude_lost_m": 0.0}, lim) == ["rms_rate_error_rad_s"]
    assert judge({"rms_rate_error_rad_s": math.nan, "altitude_lost_m": 2.0}, lim) == list(lim)
    assert judge({}, lim) == list(lim)


# --- determinism ---------------------------------------------------------------------------------------------

def test_a_run_is_deterministic_for_its_seed_and_differs_across_seeds(cs):
    task = Task("adrc", 0, run_seed(1, 0))
    first, again = run_task(cs, task), run_task(cs, task)
    assert first["metrics"] == again["metrics"] and first["params"] == again["params"]
    other = run_task(cs, Task("adrc", 1, run_seed(1, 1)))
    assert other["metrics"] != first["metrics"]


def test_lean_offline_path_gives_bit_identical_metrics_to_the_full_record(cs):
    scn, p = randomise(cs, 1234)
    full = run_offline(scn, "adrc", seed=1234, disturbance_phase_s=p["disturbance_phase_s"])
    lean = run_offline(scn, "adrc", seed=1234, record=False, disturbance_phase_s=p["disturbance_phase_s"])
    assert lean.metrics == full.metrics
    assert len(lean.record) == 0 and len(full.record) == round(scn.spec.duration_s * scn.rate_hz)


def test_criteria_decide_pass_and_fail(cs):
    task = Task("adrc", 0, run_seed(1, 0))
    lenient = with_criteria(cs, peak_rate_error_rad_s=100.0, rms_rate_error_rad_s=100.0, attitude_error_deg_end=180.0,
                            attitude_error_deg_settled=180.0, altitude_lost_m=100.0)
    assert run_task(lenient, task)["passed"]
    strict = with_criteria(lenient, rms_rate_error_rad_s=1e-6)
    row = run_task(strict, task)
    assert not row["passed"] and row["failed"] == ["rms_rate_error_rad_s"]


# --- resumption ----------------------------------------------------------------------------------------------

def test_restart_with_more_runs_flies_only_the_missing_ones(cs, tmp_path):
    k, n = 2, 5
    first = run_campaign(cs, plan(k, ("adrc",), 1), ResultStore(tmp_path, cs.fingerprint), ONE_WORKER, 1)
    assert first.executed == k
    before = (tmp_path / "runs.jsonl").read_text(encoding="utf-8")
    second = run_campaign(cs, plan(n, ("adrc",), 1), ResultStore(tmp_path, cs.fingerprint), ONE_WORKER, 1)
    assert second.executed == n - k
    assert (tmp_path / "runs.jsonl").read_text(encoding="utf-8").startswith(before)
    rows = jsonl_rows(tmp_path / "runs.jsonl")
    assert sorted(r["index"] for r in rows) == list(range(n))
    third = run_campaign(cs, plan(n, ("adrc",), 1), ResultStore(tmp_path, cs.fingerprint), ONE_WORKER, 1)
    assert third.executed == 0 and [r["index"] for r in third.rows] == list(range(n))


def test_results_of_a_changed_scenario_are_not_reused(cs, tmp_path):
    run_campaign(cs, plan(1, ("adrc",), 1), ResultStore(tmp_path, cs.fingerprint), ONE_WORKER, 1)
    changed = with_criteria(cs, rms_rate_error_rad_s=0.1)
    store = ResultStore(tmp_path, "another-fingerprint")
    again = run_campaign(changed, plan(1, ("adrc",), 1), store, ONE_WORKER, 1)
    assert again.executed == 1 and store.ignored == 1


def campaign_cmd(out, runs: int, *extra: str) -> list[str]:
    return [sys.executable, "-m", "sitl", "campaign", "--scenario", str(CAMPAIGN), "--runs", str(runs),
            "--controller", "adrc", "--workers", "1", "--out", str(out), *extra]


def test_a_killed_campaign_resumes_without_redoing_finished_runs(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    runs = 40
    proc = subprocess.Popen(campaign_cmd(tmp_path, runs), cwd=REPO, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    path = tmp_path / "runs.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if path.is_file() and path.read_text(encoding="utf-8").count("\n") >= 3:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    finished = len(jsonl_rows(path))
    assert 3 <= finished < runs, "the campaign should have been killed mid-way"
    done = subprocess.run(campaign_cmd(tmp_path, runs), cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert f"{runs - finished} flown now" in done.stdout
    rows = jsonl_rows(path)
    assert sorted(r["index"] for r in rows) == list(range(runs))


# --- backends, CLI and replay --------------------------------------------------------------------------------

def test_spawn_pool_gives_the_same_rows_as_one_process(cs, tmp_path):
    tasks = plan(2, ("adrc", "pid"), 3)
    one = run_campaign(cs, tasks, ResultStore(tmp_path / "one", cs.fingerprint), ONE_WORKER, 1)
    two = run_campaign(cs, tasks, ResultStore(tmp_path / "two", cs.fingerprint), make_pool_backend(2), 2)
    assert [r["metrics"] for r in one.rows] == [r["metrics"] for r in two.rows]
    assert two.executed == len(tasks)


def test_cli_prints_success_rate_with_wilson_ci_percentiles_and_worst_seeds(tmp_path, capsys):
    assert cli.main(["campaign", "--scenario", str(CAMPAIGN), "--runs", "3", "--controller", "both",
                     "--workers", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr()
    rates = dict(re.findall(r"(adrc|pid) +success (\d/3) = [\d.]+ %  \(95 % Wilson CI [\d.]+ % \.\. [\d.]+ %\)",
                            out.out))
    assert set(rates) == {"adrc", "pid"}
    if rates["adrc"] == "3/3":
        assert "(95 % Wilson CI 43.85 % .. 100.00 %)" in out.out
    assert "| peak_rate_error_rad_s (rad/s) |" in out.out and "p99" in out.out
    assert "Worst runs (adrc), for replay:" in out.out and "--replay SEED" in out.out
    assert "] 6/6 100.0 %" in out.err  # the progress bar is on stderr
    assert (tmp_path / "summary.md").read_text(encoding="utf-8").startswith("# Campaign")


def test_replay_reruns_one_seed_and_writes_its_flight_record(tmp_path, capsys):
    assert cli.main(["campaign", "--scenario", str(CAMPAIGN), "--runs", "1", "--controller", "adrc",
                     "--workers", "1", "--out", str(tmp_path)]) == 0
    row = jsonl_rows(tmp_path / "runs.jsonl")[0]
    capsys.readouterr()
    assert cli.main(["campaign", "--scenario", str(CAMPAIGN), "--controller", "adrc", "--out", str(tmp_path),
                     "--replay", str(row["seed"])]) == 0
    out = capsys.readouterr().out
    record = tmp_path / f"replay_adrc_seed{row['seed']}.csv"
    assert record.is_file() and f"flight record: {record}" in out
    assert f"{row['metrics']['rms_rate_error_rad_s']:.4g}" in out  # same run, same numbers
