"""The onboard double flip, read back from the daemon's ULog with pyulog as a PX4 user would read it.

One flight (SITL + daemon + `python -m autopilot.gcs flip --axis pitch --turns 2`, lockstep at --speed 0,
the realistic vehicle) with a parameter file that moves two parameters off their defaults, so "the values
at arming" are not simply the defaults. The truth log is the judge of the rotation: the body rate in
``vehicle_angular_velocity`` (the rate loop's filtered, bias-free gyro) integrated over the flip, from
the first ``flip_status`` sample to the last, against the true body rate over the same stretch of
simulated time (both logs stamp sensor time).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml
from pyulog import ULog

from autopilot.daemon import ulog_topics
from autopilot.params import store
from autopilot.params.defs import PARAM_DEFS
from autopilot.params.registry import ParamRegistry
from autopilot.params.types import to_float32
from autopilot.params.vehicle_defaults import vehicle_defaults
from autopilot.params.vehicle_file import load_vehicle
from sitl.eval.flight_report import load_csv, load_ulog_record, summarize

import harness
import ulog_helpers as uh

ROTATION_TOLERANCE_DEG = 1.0
PARAMS_AT_ARMING = {"COM_DL_LOSS_T": 20.0, "MC_RR_INT_LIM": 90.0}  # off their defaults, harmless to the flight
FLIP_PHASES = ("ELEVATION", "INCREASE", "TOP", "DECREASE", "HOVER", "DONE")
T, WY = 0, 6  # truth-log columns (sitl/server/truth_log.py)


@dataclass
class Flown:
    log_dir: Path
    truth: np.ndarray
    ulog: ULog
    path: Path


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Flown]:
    tmp = tmp_path_factory.mktemp("ulog_flip")
    params = tmp / "params.yaml"
    params.write_text(yaml.safe_dump(PARAMS_AT_ARMING))
    with harness.stack(tmp, gcs_client=False, daemon_extra=["--params", str(params)]) as s:
        gcs = s.run_ground_station(["--timeout", "30", "flip", "--axis", "pitch", "--turns", "2"], timeout_s=120)
        codes = s.close()
    assert gcs.returncode == 0 and codes == {"daemon": 0, "sitl": 0}, codes
    (path,) = uh.ulogs(s.log_dir)  # armed once: one file
    yield Flown(s.log_dir, np.loadtxt(s.truth_log, delimiter=",", skiprows=1), uh.read(path), path)


def test_the_rotation_integrated_from_vehicle_angular_velocity_matches_the_truth_within_1_deg(flown: Flown) -> None:
    av = flown.ulog.get_dataset("vehicle_angular_velocity").data
    flip = flown.ulog.get_dataset("flip_status").data
    t0, t1 = int(flip["timestamp"][0]), int(flip["timestamp"][-1])
    t = av["timestamp"].astype(np.int64)
    inside = (t >= t0) & (t <= t1)
    dt_s = np.diff(t, prepend=t[0]) * 1e-6
    logged_deg = math.degrees(float(np.sum(av["xyz[1]"][inside] * dt_s[inside])))
    truth_t = np.round(flown.truth[:, T] * 1e6).astype(np.int64)
    near = (truth_t >= t0) & (truth_t <= t1)
    true_dt = np.diff(flown.truth[:, T], append=flown.truth[-1, T] + 0.002)
    true_deg = math.degrees(float(np.sum(flown.truth[near, WY] * true_dt[near])))
    assert abs(true_deg) > 700.0  # the flip is in the window
    assert logged_deg == pytest.approx(true_deg, abs=ROTATION_TOLERANCE_DEG)
    # flip_status says the same: its pitch rotation at the end of the flip
    assert math.degrees(float(flip["rotation_rad[1]"][-1])) == pytest.approx(logged_deg, abs=ROTATION_TOLERANCE_DEG)


def test_every_parameter_is_logged_with_its_value_at_arming(flown: Flown) -> None:
    expected = ParamRegistry(PARAM_DEFS)  # as the daemon builds it: defaults from its vehicle file, then the file
    assert not expected.rebase_defaults(vehicle_defaults(load_vehicle(harness.REPO / "config" / "vehicle.yaml")))
    assert not store.load(expected, flown.path.parent.parent / "params.yaml")
    logged = flown.ulog.initial_parameters
    assert set(logged) == set(expected.names())
    for name, value in expected.values().items():
        assert logged[name] == pytest.approx(to_float32(float(value)), rel=1e-6), name
    assert logged["COM_DL_LOSS_T"] == 20.0 and logged["MC_RR_INT_LIM"] == 90.0


def test_each_flip_phase_and_the_arming_are_logged_messages_in_order(flown: Flown) -> None:
    texts = [m.message for m in flown.ulog.logged_messages]
    for phase in FLIP_PHASES:
        assert f"FLIP: {phase}" in texts, texts
    order = [texts.index(f"FLIP: {p}") for p in FLIP_PHASES]
    assert order == sorted(order)
    assert texts[0] == "Armed" and "Disarmed" in texts
    assert {m.log_level_str() for m in flown.ulog.logged_messages} <= {"INFO", "NOTICE", "WARNING"}


def test_the_topics_carry_px4s_field_names(flown: Flown) -> None:
    for topic in ulog_topics.ALL_TOPICS:
        data = flown.ulog.get_dataset(topic.name).data
        assert set(topic.field_names()) == set(data), topic.name
    status = flown.ulog.get_dataset("vehicle_status").data
    assert status["arming_state"][0] == ulog_topics.ARMING_STATE_ARMED
    assert status["arming_state"][-1] == ulog_topics.ARMING_STATE_DISARMED
    assert flown.ulog.get_dataset("vehicle_land_detected").data["landed"][-1] == 1
    battery = flown.ulog.get_dataset("battery_status").data
    assert 14.0 < float(np.median(battery["voltage_v"])) < 17.0  # the realistic vehicle's 4S pack
    assert battery["cell_count"][0] == 4


def test_the_flight_report_reads_from_the_ulog_what_it_read_from_the_csv_record(flown: Flown) -> None:
    truth = load_csv(flown.log_dir.parent / "sitl_truth.csv")
    from_ulog = summarize(truth, load_ulog_record(flown.path)).as_dict()
    from_csv = summarize(truth, load_csv(flown.log_dir / "flight_record.csv")).as_dict()
    assert from_ulog["rotation_deg"] > 700.0
    assert from_ulog == pytest.approx(from_csv, rel=1e-5)  # float32 in the ULog, 7 digits in the CSV


def test_ulog_info_and_ulog2csv_read_it_without_warnings(flown: Flown, tmp_path: Path) -> None:
    info, csvs = uh.run_tools(flown.path, tmp_path / "csv")
    assert "vehicle_angular_velocity" in info
    stem = flown.path.stem
    assert {p.name for p in csvs} == {f"{stem}_{t.name}_0.csv" for t in ulog_topics.ALL_TOPICS}


def set_sdlog_mode(g: harness.Gcs, value: int) -> None:
    M = harness.mavutil.mavlink
    wire = struct.unpack("<f", struct.pack("<i", value))[0]  # an int32 parameter's bytes (PARAM_ENCODE_BYTEWISE)
    g.conn.mav.param_set_send(1, 1, b"SDLOG_MODE", wire, M.MAV_PARAM_TYPE_INT32)
    echo = g.recv("PARAM_VALUE", cond=lambda m: m.param_id == "SDLOG_MODE")
    assert struct.unpack("<i", struct.pack("<f", echo.param_value))[0] == value


def test_each_arming_gets_its_own_file_and_sdlog_mode_minus_1_writes_none(tmp_path: Path) -> None:
    """Two armings: two files. Armed with SDLOG_MODE -1: none, until it is set to 0 in flight (a third file,
    without the arming text), which ends when it is set back to -1."""
    M = harness.mavutil.mavlink
    with harness.stack(tmp_path) as s:
        g = s.gcs
        g.wait_vehicle()
        for _ in range(2):
            assert g.arm().result == M.MAV_RESULT_ACCEPTED
            g.recv("ATTITUDE")
            assert g.arm(False).result == M.MAV_RESULT_ACCEPTED
        set_sdlog_mode(g, -1)
        assert g.arm().result == M.MAV_RESULT_ACCEPTED
        g.recv("ATTITUDE")
        set_sdlog_mode(g, 0)
        g.recv("ATTITUDE")
        set_sdlog_mode(g, -1)
        assert g.arm(False).result == M.MAV_RESULT_ACCEPTED
        assert s.close() == {"daemon": 0, "sitl": 0}
    paths = uh.ulogs(s.log_dir)
    assert [p.name.split("_")[1] for p in paths] == ["1", "2", "3"]
    for p in paths[:2]:
        texts = [m.message for m in uh.read(p).logged_messages]
        assert texts[0] == "Armed" and texts.count("Armed") == 1 and "Disarmed" in texts, texts
    third = uh.read(paths[2])
    assert not {"Armed", "Disarmed"} & {m.message for m in third.logged_messages}
    assert third.initial_parameters["SDLOG_MODE"] == 0
    assert len(third.get_dataset("vehicle_angular_velocity").data["timestamp"]) > 0
