"""The ULog encoding (autopilot/daemon/ulog_file.py) read back by pyulog, the reader PX4 users run.

Files are built here from the encoder's pieces, as the daemon builds them, so each property is checked
alone: values of every field type come back exactly, parameters and their changes, logged messages with
their levels, a file cut after any flush reads up to it, and file names number on.
"""

from __future__ import annotations

import struct
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest

from autopilot.daemon import ulog_file as ulog
from autopilot.daemon.ulog_recorder import next_log_path
from autopilot.daemon.ulog_topics import STEP_TOPICS, StepPacker

import ulog_helpers as uh

MIXED = ulog.Topic("mixed", (("int8_t", "phase"), ("uint16_t", "flags"), ("float[3]", "xyz"), ("bool", "ok"),
                             ("uint64_t", "big"), ("double", "d")), 0)
OTHER = ulog.Topic("other", (("float", "v"),), 1)


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def write(path: Path, batches: list[list[bytes]]) -> None:
    """A file as the daemon writes one: the definitions, then each batch of messages as one flush."""
    head = ulog.definitions(1000, [ulog.info_string("sys_name", "test")], [MIXED, OTHER],
                            [ulog.parameter("ATT_CTRL", 0, ulog.PARAM_INT), ulog.parameter("ADRC_LAMBDA", 60.0,
                                                                                            ulog.PARAM_FLOAT)])
    f = ulog.UlogFile(path, head)
    for batch in batches:
        for m in batch:
            f.write(m)
        f.flush()
    f.close()


def test_every_field_type_reads_back_exactly(tmp_path: Path) -> None:
    rows = [(-1, 0xFFFF, (0.5, -2.25, 1e-3), True, 2**63 + 5, 1.0 / 3.0), (5, 3, (1.0, 2.0, 3.0), False, 0, -7.5)]
    path = tmp_path / "a.ulg"
    write(path, [[MIXED.data(2000 + 10 * i, *r[:2], *r[2], *r[3:]) for i, r in enumerate(rows)]  # arrays flattened
                 + [OTHER.data(2005, 9.5)]])
    u = uh.read(path)
    d = u.get_dataset("mixed").data
    assert list(d["timestamp"]) == [2000, 2010]
    assert list(d["phase"]) == [-1, 5] and list(d["flags"]) == [0xFFFF, 3] and list(d["ok"]) == [1, 0]
    assert list(d["big"]) == [2**63 + 5, 0] and list(d["d"]) == [1.0 / 3.0, -7.5]
    assert [d[f"xyz[{i}]"][0] for i in range(3)] == [f32(0.5), f32(-2.25), f32(1e-3)]
    assert set(d) == set(MIXED.field_names())
    assert list(u.get_dataset("other").data["v"]) == [9.5]
    assert u.msg_info_dict["sys_name"] == "test" and u.start_timestamp == 1000


def test_parameters_at_the_start_and_their_changes_with_the_time_they_took_effect(tmp_path: Path) -> None:
    path = tmp_path / "p.ulg"
    write(path, [[OTHER.data(5000, 1.0), ulog.parameter("ADRC_LAMBDA", 30.0, ulog.PARAM_FLOAT),
                  ulog.parameter("ATT_CTRL", 1, ulog.PARAM_INT), OTHER.data(6000, 2.0)]])
    u = uh.read(path)
    assert u.initial_parameters == {"ATT_CTRL": 0, "ADRC_LAMBDA": 60.0}
    assert isinstance(u.initial_parameters["ATT_CTRL"], int)
    assert u.changed_parameters == [(5000, "ADRC_LAMBDA", 30.0), (5000, "ATT_CTRL", 1)]


def test_logged_messages_keep_their_level_time_and_text(tmp_path: Path) -> None:
    path = tmp_path / "l.ulg"
    write(path, [[ulog.logging(6, 1500, "Armed"), ulog.logging(4, 2500, "FLIP: aborted by mode change"),
                  ulog.logging(2, 3500, "IMU lost")]])
    msgs = uh.read(path).logged_messages
    assert [(m.timestamp, m.log_level_str(), m.message) for m in msgs] == [
        (1500, "INFO", "Armed"), (2500, "WARNING", "FLIP: aborted by mode change"), (3500, "CRITICAL", "IMU lost")]


@pytest.mark.parametrize("flushes_kept", [0, 1, 2])
def test_a_file_cut_after_any_flush_reads_up_to_that_flush_without_warnings(tmp_path: Path,
                                                                            flushes_kept: int) -> None:
    """What SIGKILL leaves: the bytes of the flushes done, and nothing of the ones not done."""
    full = tmp_path / "full.ulg"
    batches = [[OTHER.data(1000 * (k + 1) + i, float(i)) for i in range(50)] for k in range(3)]
    write(full, batches)
    head = len(ulog.definitions(1000, [ulog.info_string("sys_name", "test")], [MIXED, OTHER], [
        ulog.parameter("ATT_CTRL", 0, ulog.PARAM_INT), ulog.parameter("ADRC_LAMBDA", 60.0, ulog.PARAM_FLOAT)]))
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(full.read_bytes()[:head + sum(len(b"".join(b)) for b in batches[:flushes_kept])])
    uh.run_tools(cut, tmp_path / "csv")
    u = uh.read(cut)
    names = {d.name for d in u.data_list}
    if flushes_kept == 0:
        assert names == set()  # definitions only: a file killed in its first second
    else:
        assert len(u.get_dataset("other").data["v"]) == 50 * flushes_kept


def test_the_step_packer_packs_each_step_topic_as_its_own_message(tmp_path: Path) -> None:
    packed = StepPacker().pack(7000, 2000, (0.1, 0.2, 0.3), (1.0, 2.0, 3.0), 0.5, (1.0, 0.0, 0.0, 0.0),
                               (0.0, 1.0, 0.0, 0.0), (0.1, 0.2, 0.3, 0.4), (0.4, 0.5, 0.6), (0.0, 0.0, -9.8), -5.0,
                               0.25, (0.01, 0.02, 0.03), (0.1, 0.2, 0.3), (0.7, 0.8, 0.9), (1.5, 1.6, 1.7),
                               (1.4, 1.5, 1.6), True)
    path = tmp_path / "s.ulg"
    f = ulog.UlogFile(path, ulog.definitions(7000, [], STEP_TOPICS, []))
    f.write(packed)
    f.close()
    u = uh.read(path)
    assert np.isclose(u.get_dataset("vehicle_angular_velocity").data["xyz[2]"][0], 0.3)
    assert u.get_dataset("vehicle_rates_setpoint").data["thrust_body[2]"][0] == -0.5
    assert u.get_dataset("vehicle_attitude_setpoint").data["q_d[1]"][0] == 1.0
    motors = u.get_dataset("actuator_motors").data
    assert np.isclose(motors["control[3]"][0], 0.4) and np.isnan(motors["control[4]"][0])
    assert u.get_dataset("sensor_combined").data["gyro_integral_dt"][0] == 2000
    assert u.get_dataset("vehicle_local_position").data["z"][0] == -5.0
    adrc = u.get_dataset("adrc_status").data
    assert np.isclose(adrc["s[1]"][0], 0.8) and adrc["saturated"][0] == 1


def test_log_files_number_on_from_the_highest_in_the_folder(tmp_path: Path) -> None:
    when = datetime(2026, 12, 17, 13, 5, 9, tzinfo=UTC)
    assert next_log_path(tmp_path, when).name == "log_1_2026-12-17-13-05-09.ulg"
    for name in ("log_1_x.ulg", "log_7_y.ulg", "log_notanumber.ulg"):  # valid files: the session reads them all
        (tmp_path / name).write_bytes(ulog.definitions(0, [], [OTHER], []))
    assert next_log_path(tmp_path, when).name == "log_8_2026-12-17-13-05-09.ulg"


def test_a_message_too_long_for_its_uint16_size_is_refused() -> None:
    with pytest.raises(ValueError, match="at most 65535"):
        ulog.message(b"L", bytes(70000))
