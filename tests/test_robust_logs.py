"""Nothing lost: logs flushed every second and closed on SIGTERM, readable after SIGKILL, parameters atomic.

After SIGTERM every log is complete. After SIGKILL at a random (seeded)
moment every log still parses up to its last flush, which is at most about a
second old: the tlogs with pymavlink's reader, flight_record.csv and the
SITL's truth log as CSV whose only possibly incomplete line is the last, the
ULog with pyulog, and ``ulog_info`` / ``ulog2csv`` print no warning about it.
Parameter files are written to a temporary file, fsynced and renamed, so a
kill mid-write leaves the old file or the new one; a corrupt one at start-up
is reported (log and STATUSTEXT) and moved aside.
"""

from __future__ import annotations

import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from autopilot.daemon.flight_log import COLUMNS as RECORD_COLUMNS
from autopilot.params import store
from autopilot.params.defs import PARAM_DEFS
from autopilot.params.registry import ParamRegistry
from sitl.server.truth_log import COLUMNS, ROTOR_COLUMNS

import harness
import ulog_helpers as uh

TRUTH_COLUMNS = COLUMNS + ROTOR_COLUMNS  # the default (realistic) vehicle reports its rotors: speeds logged

M = harness.mavutil.mavlink
LINKS = ("sim", "gcs", "api")
FLUSH_SLACK_S = 1.6  # flushed at least every second; plus one tick and a little scheduling


def csv_rows(path: Path, columns: tuple[str, ...]) -> tuple[list[list[float]], bool]:
    """Complete rows as floats; and whether the file ended mid-line (allowed only after a kill)."""
    text = path.read_text()
    lines = text.split("\n")
    assert lines[0] == ",".join(columns)
    partial = lines[-1] != ""
    rows = [[float(x) for x in line.split(",")] for line in lines[1:-1]]
    assert all(len(r) == len(columns) for r in rows)
    return rows, partial


def fly(tmp: Path) -> harness.Stack:
    s = harness.Stack(tmp, speed=1.0, sitl_extra=["--truth-hz", "50"])
    g = s.gcs
    g.wait_vehicle()
    assert g.arm().result == M.MAV_RESULT_ACCEPTED
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0).result == M.MAV_RESULT_ACCEPTED
    return s


def sim_time_now(g: harness.Gcs) -> float:
    return g.recv("ATTITUDE").time_boot_ms / 1000.0


def last_ulog_sample_s(log_dir: Path, out_dir: Path) -> tuple[float, list[tuple[int, str, float]]]:
    """The one ULog of the flight, read by pyulog and the two tools: its last control-step sample (sensor
    time, s) and its parameter changes."""
    (path,) = uh.ulogs(log_dir)
    uh.run_tools(path, out_dir)
    u = uh.read(path)
    return float(u.get_dataset("vehicle_angular_velocity").data["timestamp"][-1]) * 1e-6, u.changed_parameters


def test_on_sigterm_every_log_is_complete_and_closed(tmp_path: Path) -> None:
    s = fly(tmp_path)
    try:
        g = s.gcs
        g.conn.mav.param_set_send(1, 1, b"COM_DL_LOSS_T", 25.0, M.MAV_PARAM_TYPE_REAL32)
        g.recv("PARAM_VALUE", cond=lambda m: m.param_id == "COM_DL_LOSS_T" and m.param_value == 25.0)
        time.sleep(1.5)
        t_sim = sim_time_now(s.gcs)
        assert s.daemon.stop() == 0 and s.sitl.stop() == 0
    finally:
        s.close()
    record, partial = csv_rows(s.log_dir / "flight_record.csv", RECORD_COLUMNS)
    assert not partial and record[-1][0] >= t_sim
    truth, partial = csv_rows(s.truth_log, TRUTH_COLUMNS)
    assert not partial and truth[-1][0] >= t_sim
    for name in LINKS:
        msgs = harness.read_tlog(s.log_dir / f"{name}.tlog")
        assert msgs and (s.log_dir / f"{name}.tlog").stat().st_size > 0
    assert json.loads((s.log_dir / "latency.json").read_text())["steps"] > 0
    assert "links" in json.loads((s.log_dir / "links.json").read_text())
    t_ulog, changes = last_ulog_sample_s(s.log_dir, tmp_path / "csv")
    assert t_ulog >= t_sim
    assert [(name, value) for _, name, value in changes] == [("COM_DL_LOSS_T", 25.0)]


@pytest.mark.parametrize("seed", [11])
def test_after_sigkill_at_a_random_moment_every_log_parses_up_to_a_flush_at_most_a_second_old(
        tmp_path: Path, seed: int) -> None:
    rng = random.Random(seed)
    s = fly(tmp_path)
    try:
        time.sleep(rng.uniform(1.5, 3.5))
        t_sim = sim_time_now(s.gcs)
        t_wall = time.time()
        for p in (s.daemon, s.sitl):
            p.p.send_signal(signal.SIGKILL)
        for p in (s.daemon, s.sitl):
            p.p.wait(10)
    finally:
        s.close()
    record, _ = csv_rows(s.log_dir / "flight_record.csv", RECORD_COLUMNS)
    assert record and record[-1][0] >= t_sim - FLUSH_SLACK_S, (record[-1][0], t_sim)
    truth, _ = csv_rows(s.truth_log, TRUTH_COLUMNS)
    assert truth and truth[-1][0] >= t_sim - FLUSH_SLACK_S, (truth[-1][0], t_sim)
    for name in LINKS:
        msgs = harness.read_tlog(s.log_dir / f"{name}.tlog")
        assert msgs, name
        if name != "api":  # nobody talks on the API link: its tlog holds a heartbeat a second at most
            assert msgs[-1]._timestamp >= t_wall - FLUSH_SLACK_S, (name, t_wall - msgs[-1]._timestamp)
    t_ulog, _ = last_ulog_sample_s(s.log_dir, tmp_path / "csv")
    assert t_ulog >= t_sim - FLUSH_SLACK_S, (t_ulog, t_sim)


SAVE_LOOP = """
import sys
from autopilot.params import store
from autopilot.params.registry import ParamRegistry
from autopilot.params.defs import PARAM_DEFS
reg = ParamRegistry(PARAM_DEFS)
print("ready", flush=True)
i = 0
while True:
    i += 1
    reg.set("MPC_LAND_SPEED", 0.5 + (i % 10) * 0.1)
    reg.set("MIS_TAKEOFF_ALT", 1.0 + (i % 7))
    store.save(reg.non_default(), sys.argv[1])
"""


def test_a_parameter_file_killed_mid_save_is_always_the_old_or_the_new_one(tmp_path: Path) -> None:
    rng = random.Random(5)
    path = tmp_path / "params.yaml"
    for _ in range(12):
        p = subprocess.Popen([sys.executable, "-c", SAVE_LOOP, str(path)], cwd=harness.REPO, env=harness.env(),
                             stdout=subprocess.PIPE)
        assert p.stdout is not None and p.stdout.readline().strip() == b"ready"
        time.sleep(rng.uniform(0.01, 0.2))
        p.send_signal(signal.SIGKILL)
        p.wait(10)
        p.stdout.close()
        if not path.exists():
            continue
        data = yaml.safe_load(path.read_text())
        assert set(data) <= {"MPC_LAND_SPEED", "MIS_TAKEOFF_ALT"} and data
        reg = ParamRegistry(PARAM_DEFS)
        assert store.load(reg, path) == []
    assert path.exists()
    assert not list(tmp_path.glob("params.yaml.corrupt*"))


def test_a_corrupt_parameter_file_at_start_up_is_reported_and_moved_aside(tmp_path: Path) -> None:
    log_dir = tmp_path / "daemon_logs"
    log_dir.mkdir()
    garbage = b"ADRC_LAMBDA: [unterminated\n\x00\xff"
    (log_dir / "params.yaml").write_bytes(garbage)
    with harness.stack(tmp_path) as s:
        g = s.gcs
        text = g.recv("STATUSTEXT", cond=lambda m: "Params" in m.text).text
        assert "corrupt" in text and "moved aside" in text
        g.wait_vehicle()
        g.conn.mav.param_request_read_send(1, 1, b"ADRC_LAMBDA", -1)
        value = g.recv("PARAM_VALUE", cond=lambda m: m.param_id == "ADRC_LAMBDA").param_value
        assert value == pytest.approx(next(d.default for d in PARAM_DEFS if d.name == "ADRC_LAMBDA"))
    assert (log_dir / "params.yaml.corrupt-1").read_bytes() == garbage
    assert "corrupt" in s.daemon.stderr() and "moved to" in s.daemon.stderr()
