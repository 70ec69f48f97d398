"""The daemon's logs open with the standard tools: tlogs in pymavlink's mavlogdump.py, and the
control-rate flight record and the SITL truth log with the project's own reader, joined on sim time."""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import sys
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil

from autopilot.daemon import flight_log
from sitl.eval.flight_report import join, load_csv
from sitl.server import truth_log

import harness
import interop_helpers as ih

M = mavutil.mavlink
TAKEOFF_ALT_M = 3.0
LOITER = (4, 3)  # PX4 (main, sub)
TAKEOFF = (4, 2)
EXPECTED_TYPES = {
    "sim": {"HEARTBEAT", "HIL_SENSOR", "HIL_ACTUATOR_CONTROLS", "HIL_STATE_QUATERNION"},
    "gcs": {"HEARTBEAT", "SYS_STATUS", "EXTENDED_SYS_STATE", "ATTITUDE", "ATTITUDE_QUATERNION", "ATTITUDE_TARGET",
            "LOCAL_POSITION_NED", "ACTUATOR_OUTPUT_STATUS", "DEBUG_VECT", "STATUSTEXT", "COMMAND_LONG",
            "COMMAND_ACK"},
    "api": {"HEARTBEAT", "SYS_STATUS", "ATTITUDE", "ATTITUDE_QUATERNION", "ATTITUDE_TARGET", "STATUSTEXT"},
}


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> Iterator[harness.Stack]:
    """A short lockstep flight, logs closed: arm, take off, hold, then the daemon is stopped."""
    tmp = tmp_path_factory.mktemp("logs")
    with harness.stack(tmp) as s:
        g = s.gcs
        g.wait_vehicle()
        assert g.arm().result == M.MAV_RESULT_ACCEPTED
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, TAKEOFF_ALT_M).result == M.MAV_RESULT_ACCEPTED
        g.recv("STATUSTEXT", timeout_s=60, cond=lambda m: "takeoff done" in m.text)
        g.recv("ATTITUDE_QUATERNION")
    assert s.daemon.p.returncode == 0 and s.sitl.p.returncode == 0
    yield s


def mavlogdump(*args: str | Path) -> str:
    r = subprocess.run([sys.executable, str(ih.tool("mavlogdump.py")), *map(str, args)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@pytest.mark.parametrize("link", ["sim", "gcs", "api"])
def test_mavlogdump_lists_the_message_types_of_each_link_tlog(flown: harness.Stack, link: str) -> None:
    types = set(mavlogdump("--show-types", flown.log_dir / f"{link}.tlog").split())
    assert EXPECTED_TYPES[link] <= types, EXPECTED_TYPES[link] - types
    assert "BAD_DATA" not in types


def test_mavlogdump_prints_every_attitude_the_daemon_logged(flown: harness.Stack) -> None:
    tlog = flown.log_dir / "gcs.tlog"
    lines = [ln for ln in mavlogdump("--types", "ATTITUDE", tlog).splitlines() if "ATTITUDE {" in ln]
    ours = Counter(m.get_type() for m in harness.read_tlog(tlog))
    assert len(lines) == ours["ATTITUDE"] > 0
    roll = [float(re.search(r"roll : (\S+),", ln)[1]) for ln in lines]  # type: ignore[index]
    assert max(abs(r) for r in roll) < 0.2  # a level takeoff


def test_flight_record_and_truth_log_load_with_their_documented_columns_and_agree(flown: harness.Stack) -> None:
    rec_path = flown.log_dir / "flight_record.csv"
    assert rec_path.read_text().split("\n", 1)[0].split(",") == list(flight_log.COLUMNS)
    # The default vehicle (the realistic one) has ESC telemetry: the truth log has its rotor speeds too.
    assert flown.truth_log.read_text().split("\n", 1)[0].split(",") == [*truth_log.COLUMNS, *truth_log.ROTOR_COLUMNS]
    record, truth = load_csv(rec_path), load_csv(flown.truth_log)
    t = record["t_s"]
    assert len(t) > 1000 and np.all(np.diff(t) > 0)
    assert np.median(np.diff(t)) == pytest.approx(0.002, abs=1e-6)  # one row per 500 Hz control step
    assert all(np.all(np.isfinite(record[c])) for c in flight_log.COLUMNS)
    assert all(np.all((record[f"m{i}"] >= 0.0) & (record[f"m{i}"] <= 1.0)) for i in range(1, 5))
    assert record["armed"][0] == 0 and record["armed"][-1] == 1
    # mode is custom_mode at 7 significant digits: decode (main, sub) by rounding.
    modes = np.round(record["mode"] / 65536.0).astype(np.int64)
    seen = set(zip((modes % 256).tolist(), (modes // 256).tolist(), strict=True))
    assert {TAKEOFF, LOITER} <= seen, seen
    # Joined on simulation time, the daemon's estimate matches the plant's truth.
    it, ir = join(truth, record)
    assert len(ir) > 0.95 * len(t)
    q_est = np.stack([record[c][ir] for c in ("qew", "qex", "qey", "qez")], axis=1)
    q_true = np.stack([truth[c][it] for c in ("qw", "qx", "qy", "qz")], axis=1)
    err_deg = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(q_est * q_true, axis=1)), 0.0, 1.0)))
    assert np.max(err_deg) < 2.0, np.max(err_deg)
    hold = record["armed"][ir] == 1
    assert np.max(np.abs(record["ze"][ir][hold] - truth["z"][it][hold])) < 0.5
    assert -truth["z"][-1] == pytest.approx(TAKEOFF_ALT_M, abs=0.3)


def test_the_tools_are_installed_by_the_test_extra() -> None:
    """A missing tool fails here, by name, rather than skips: the test extra brings them all."""
    import mavsdk

    assert int(importlib.metadata.version("mavsdk").split(".")[0]) >= 4
    lib = Path(mavsdk.__file__).parent / "lib" / "libcmavsdk.so"
    assert lib.is_file(), "the mavsdk wheel ships MAVSDK itself (no mavsdk_server, nothing fetched at run time)"
    assert importlib.metadata.version("MAVProxy")
    for script in ("mavproxy.py", "mavlogdump.py"):
        ih.tool(script)
