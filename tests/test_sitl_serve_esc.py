"""ESC telemetry on the sim link, seen by a controller: one ESC_STATUS before each HIL_SENSOR, delayed and noisy.

A real ``python -m sitl serve`` in lockstep, played by a raw socket. The
ESC_STATUS frames are decoded here from the message's definition (common.xml
id 291, CRC_EXTRA 10; pymavlink 2.4.50 lacks it and reads it as UNKNOWN_291)
with pymavlink's CRC, independently of the plant's encoder, and checked
against the rotor speeds in the truth log (o1..o4).
"""

from __future__ import annotations

import math
import statistics
import struct

import yaml
from pymavlink.generator import mavcrc

from autopilot.mavlink.framing import FrameSplitter
from sitl.server.truth_log import COLUMNS, ROTOR_COLUMNS

from sitl_helpers import RATE_HZ, STEP_US, VEHICLE_FILE, airborne_scenario

NOISE_RPM = 20.0
DELAY_S = 0.01  # 5 steps at 500 Hz
DELAY_STEPS = 5
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
ESC_STATUS = struct.Struct("<Q4i4f4fB")  # time_usec, rpm[4], voltage[4], current[4], index (57 bytes)


def decode_esc_status(frame: bytes) -> tuple[int, tuple[int, ...], tuple[float, ...]] | None:
    """(time_usec, rpm[4], voltage[4] + current[4]) of a lone MAVLink 2 ESC_STATUS frame, else None."""
    if len(frame) < 12 or frame[0] != 0xFD or int.from_bytes(frame[7:10], "little") != 291:
        return None
    n = frame[1]
    assert len(frame) == 12 + n
    crc = mavcrc.x25crc(frame[1:10 + n])
    crc.accumulate(bytes((10,)))
    assert crc.crc == struct.unpack("<H", frame[10 + n:])[0]
    time_usec, *rest = ESC_STATUS.unpack(frame[10:10 + n].ljust(ESC_STATUS.size, b"\0"))
    assert rest[12] == 0  # index of the first ESC
    return time_usec, tuple(rest[:4]), tuple(rest[4:12])


def esc_vehicle(tmp_path):
    data = yaml.safe_load(VEHICLE_FILE.read_text())
    data["esc_telemetry"] = {"enabled": True, "rpm_noise": NOISE_RPM, "delay_s": DELAY_S}
    path = tmp_path / "vehicle_esc.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def frames(ctl):
    """Each frame the plant sends, whole: a datagram is one, a TCP stream is cut back into them."""
    splitter = FrameSplitter()
    while True:
        yield from splitter.feed(ctl.sock.recv(65536))


def fly_collecting_esc(ctl, n: int, command):
    """Answer n samples; the ESC_STATUS that came before each HIL_SENSOR, None where none did."""
    by_time: dict[int, tuple] = {}
    pending = None
    incoming = frames(ctl)
    while len(by_time) < n:
        data = next(incoming)
        esc = decode_esc_status(data)
        if esc is not None:
            assert pending is None  # one per HIL_SENSOR
            pending = esc
            continue
        for msg in ctl.parser.parse_buffer(data) or []:
            ctl.seen[msg.get_type()] += 1
            if msg.get_type() == "HIL_SENSOR":
                first = by_time.setdefault(msg.time_usec, pending)
                assert first == pending  # a resent sample comes with the same report
                pending = None
                ctl.answer(msg, command(len(by_time)))
    return [by_time[k * STEP_US] for k in range(n)]


def read_rows(path):
    lines = path.read_text().splitlines()
    header = tuple(lines[0].split(","))
    return header, [dict(zip(header, map(float, line.split(",")))) for line in lines[1:]]


def test_lockstep_sends_each_sample_with_the_rotor_rpm_delay_s_old_within_the_noise(sitl, tmp_path):
    """Commands alternate 0.35 / 0.65 every 50 steps, so the rotors (tau 25 ms) swing between 350 and
    650 rad/s and change by up to ~300 * 2 / 25 = 24 rad/s = 230 rpm a step: a report one step off
    would be far outside the 20 rpm noise. Each report at step k is rotor speed o(k - 5) of the truth
    log in rpm (9.549 o) within 5 sigma = 100 rpm, the residuals' spread is 20 rpm (+-20 %), and lag
    5 fits better than 4 or 6 by far. Voltage and current are 0 (no battery model yet)."""
    log_path = tmp_path / "truth.csv"
    s = sitl("--scenario", str(airborne_scenario(tmp_path, duration_s=1.0)), "--vehicle", str(esc_vehicle(tmp_path)),
             "--truth-log", str(log_path))
    ctl = s.controller()
    reports = fly_collecting_esc(ctl, RATE_HZ, lambda k: (0.35 if (k // 50) % 2 == 0 else 0.65,) * 4)
    assert s.wait() == 0
    assert all(r is not None and r[0] == k * STEP_US for k, r in enumerate(reports))
    assert all(r[2] == (0.0,) * 8 for r in reports)
    header, rows = read_rows(log_path)
    assert header == COLUMNS + ROTOR_COLUMNS and len(rows) == RATE_HZ

    def residuals(lag: int) -> list[float]:
        return [r[1][i] - rows[max(0, k - lag)][f"o{i + 1}"] * RPM_PER_RAD_S
                for k, r in enumerate(reports) if k >= 10 for i in range(4)]

    res = residuals(DELAY_STEPS)
    assert max(abs(x) for x in res) < 5 * NOISE_RPM
    assert 0.8 * NOISE_RPM < statistics.pstdev(res) < 1.2 * NOISE_RPM
    rms = {lag: math.sqrt(statistics.fmean(x * x for x in residuals(lag))) for lag in range(3, 8)}
    assert min(rms, key=rms.__getitem__) == DELAY_STEPS
    assert rms[DELAY_STEPS - 1] > 2 * rms[DELAY_STEPS] and rms[DELAY_STEPS + 1] > 2 * rms[DELAY_STEPS]
    swing = max(rows[k]["o1"] for k in range(RATE_HZ)) - min(rows[k]["o1"] for k in range(20, RATE_HZ))
    assert swing * RPM_PER_RAD_S > 2000  # the rotors did swing


def test_without_esc_telemetry_nothing_new_is_sent_or_logged(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--scenario", str(airborne_scenario(tmp_path, duration_s=0.2)), "--truth-log", str(log_path))
    ctl = s.controller()
    reports = fly_collecting_esc(ctl, RATE_HZ // 5, lambda k: (0.5,) * 4)
    assert s.wait() == 0
    assert reports == [None] * (RATE_HZ // 5)
    assert set(ctl.seen) <= {"HIL_SENSOR", "HIL_STATE_QUATERNION", "HEARTBEAT"}
    assert read_rows(log_path)[0] == COLUMNS
