"""``python -m sitl serve`` as a real process on real sockets: the sim link's contract, seen by a controller.

The test plays the daemon with a raw socket and pymavlink (an independent
encoder/decoder from the plant's fast codec). Every test runs over UDP and
over TCP (the ``transport`` fixture, tests/sitl_helpers.py), except those
about datagrams. Every wait is on a message with a generous timeout;
nothing is asserted on wall time.
"""

from __future__ import annotations

import json
import math
import random
import signal
import time

import pytest

from sitl.server.hil_messages import FIELDS_UPDATED

from sitl_helpers import (
    EXPECTED_FIELDS,
    HOVER,
    NOISY_VEHICLE_FILE,
    OFF,
    RATE_HZ,
    STEP_US,
    Controller,
    G,
    airborne_scenario,
    f32,
    read_log,
)

# -- lockstep on the ground --------------------------------------------------------------------------------------

def test_ground_start_in_lockstep_rests_at_zero_altitude_and_exits_0_with_a_complete_log(sitl, tmp_path):
    log_path = tmp_path / "tmp" / "truth.csv"
    s = sitl("--duration", "2", "--truth-log", str(log_path))
    ctl = s.controller()
    samples = ctl.fly(2 * RATE_HZ)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(2 * RATE_HZ)]
    assert {m.fields_updated for m in samples} == {EXPECTED_FIELDS} == {FIELDS_UPDATED}
    for m in samples:  # at rest, level, not sinking: specific force (0, 0, -g), altitude 0
        assert (m.xacc, m.yacc) == (0.0, 0.0) and m.zacc == pytest.approx(-G, abs=1e-5)
        assert (m.xgyro, m.ygyro, m.zgyro) == (0.0, 0.0, 0.0)
        assert m.pressure_alt == 0.0 and m.abs_pressure == pytest.approx(1013.25, abs=1e-3)
        assert m.diff_pressure == 0.0
    rows = read_log(log_path)
    assert len(rows) == 2 * RATE_HZ
    assert [r["t"] for r in rows] == pytest.approx([k / RATE_HZ for k in range(2 * RATE_HZ)], abs=1e-12)
    assert all(r["z"] == 0.0 and r["vz"] == 0.0 and r["on_ground"] == 1 and r["armed"] == 1 for r in rows)
    assert len(ctl.truth) == 2 * RATE_HZ // 10  # --truth-hz 50 at 500 Hz: every 10th step
    assert all(t.alt == 0 and list(t.attitude_quaternion) == [1.0, 0.0, 0.0, 0.0] for t in ctl.truth)
    assert ctl.seen["HEARTBEAT"] >= 1


def test_airborne_hover_command_holds_altitude(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--scenario", str(airborne_scenario(tmp_path)), "--truth-log", str(log_path), "--truth-hz", "500")
    samples = s.controller().fly(2 * RATE_HZ, command=lambda _: (HOVER,) * 4)
    assert s.wait() == 0
    assert all(m.pressure_alt == pytest.approx(10.0, abs=1e-3) for m in samples)
    assert all(m.zacc == pytest.approx(-G, abs=1e-3) for m in samples)
    rows = read_log(log_path)
    assert len(rows) == 2 * RATE_HZ
    assert rows[-1]["z"] == pytest.approx(-10.0, abs=1e-3) and rows[-1]["on_ground"] == 0
    assert rows[-1]["m1"] == f32(HOVER)


def test_rtt_csv_lists_every_lockstep_round_trip_on_the_monotonic_clock(sitl, tmp_path):
    before = time.monotonic()
    s = sitl("--scenario", str(airborne_scenario(tmp_path, duration_s=1.0)), "--rtt-csv", str(tmp_path / "rtt.csv"),
             "--stats-json", str(tmp_path / "stats.json"))
    s.controller().fly(RATE_HZ, command=lambda _: (HOVER,) * 4)
    assert s.wait() == 0
    after = time.monotonic()
    lines = (tmp_path / "rtt.csv").read_text().splitlines()
    assert lines[0] == "mono_s,rtt_us"
    rows = [tuple(map(float, line.split(","))) for line in lines[1:]]
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert len(rows) == stats["rtt_samples"] == RATE_HZ  # one per answered sample
    sent = [t for t, _ in rows]
    assert sent == sorted(sent) and before < sent[0] and sent[-1] < after  # this process's clock: comparable
    rtts = sorted(r for _, r in rows)
    assert rtts[0] > 0.0 and rtts[len(rtts) // 2] == pytest.approx(stats["rtt_median_us"], abs=0.1)


def test_same_seed_gives_a_byte_identical_truth_log_and_another_seed_does_not(sitl, tmp_path):
    def altitude_hold(sensor):  # closes the loop on the noisy baro, so sensor noise shapes the truth
        u = HOVER + 0.02 * (10.0 - sensor.pressure_alt)
        return (u, u, u, u)

    logs = []
    for run, seed in enumerate(("7", "7", "8")):
        path = tmp_path / f"truth{run}.csv"
        s = sitl("--scenario", str(airborne_scenario(tmp_path, duration_s=1.0)), "--vehicle",
                 str(NOISY_VEHICLE_FILE), "--seed", seed, "--truth-log", str(path))
        s.controller().fly(RATE_HZ, command=altitude_hold)
        assert s.wait() == 0
        logs.append(path.read_bytes())
    assert logs[0] == logs[1]
    assert logs[0] != logs[2]


# -- hostile input -----------------------------------------------------------------------------------------------

def garbage_datagrams(rng: random.Random, ctl: Controller):
    valid = ctl.actuator(0, (1.0,) * 4)
    bad_crc = bytearray(valid)
    bad_crc[-1] ^= 0xFF
    kinds = [
        lambda: rng.randbytes(rng.randint(1, 300)),
        lambda: valid[:rng.randint(1, len(valid) - 1)],
        lambda: bytes(bad_crc),
        lambda: b"",
        lambda: bytes((0xFD, 255, 0, 0, 0, 1, 1, 93, 0, 0)) + rng.randbytes(20),
        lambda: b"\xfd" * 64,
    ]
    while True:
        yield rng.choice(kinds)()


@pytest.mark.parametrize("transport", ["udp"])  # garbage datagrams; the stream's junk: the test after this one
def test_garbage_is_ignored_and_counted_and_non_finite_or_disarmed_commands_never_move_the_motors(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "1", "--truth-log", str(log_path))
    ctl = s.controller()
    junk = garbage_datagrams(random.Random(1234), ctl)
    phases = [((math.nan,) * 4, True), ((math.inf,) * 4, True), ((1.0,) * 4, False), ((-3.0,) * 4, True),
              ((math.nan, -math.inf, math.nan, math.inf), True)]
    per_phase = RATE_HZ // len(phases)
    samples, sent = [], 0
    while len(samples) < RATE_HZ:
        m = ctl.next_sensor()
        if not samples or m.time_usec != samples[-1].time_usec:
            samples.append(m)
        motors, armed = phases[(len(samples) - 1) // per_phase]
        ctl.send(next(junk))
        sent += 1
        ctl.answer(m, motors, armed)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(RATE_HZ)]  # garbage never steps
    rows = read_log(log_path)
    assert len(rows) == RATE_HZ
    assert all((r["m1"], r["m2"], r["m3"], r["m4"]) == OFF for r in rows)
    assert all(r["z"] == 0.0 and r["on_ground"] == 1 for r in rows)
    assert all((m.xgyro, m.ygyro, m.zgyro, m.pressure_alt) == (0.0, 0.0, 0.0, 0.0) for m in samples)
    assert s.summary("garbage") == sent
    assert s.summary("non-finite commands") >= 3 * per_phase  # the NaN, inf and mixed phases


@pytest.mark.parametrize("transport", ["tcp"])
def test_junk_between_frames_on_a_tcp_stream_is_skipped_and_counted_and_never_steps(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "0.2", "--truth-log", str(log_path))
    ctl = s.controller()
    rng = random.Random(99)
    samples = []
    while len(samples) < RATE_HZ // 5:
        m = ctl.next_sensor()
        if not samples or m.time_usec != samples[-1].time_usec:
            samples.append(m)
        answer = ctl.actuator(m.time_usec, OFF)
        # Junk without magic bytes, so it can never hold a real frame back (a false 0xFD waits for its length).
        junk = bytes(b for b in rng.randbytes(rng.randint(1, 40)) if b not in (0xFD, 0xFE)) or b"\x00"
        split = rng.randint(1, len(answer) - 1)
        ctl.send(junk + answer[:split])  # a frame cut across two writes, junk before it
        ctl.send(answer[split:])
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(RATE_HZ // 5)]  # junk never steps
    assert len(read_log(log_path)) == RATE_HZ // 5
    assert s.summary("garbage") >= 1
    assert s.summary("resends") == 0  # every answer was reassembled: none was waited for


def test_out_of_range_commands_are_clipped_to_full_throttle(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "0.1", "--truth-log", str(log_path))
    s.controller().fly(RATE_HZ // 10, command=lambda _: (7.0, 1.5, 1.0, 2.0))
    assert s.wait() == 0
    rows = read_log(log_path)
    assert all((r["m1"], r["m2"], r["m3"], r["m4"]) == (1.0, 1.0, 1.0, 1.0) for r in rows)
    assert rows[-1]["z"] < 0.0  # full throttle lifts off


# -- lifecycle ---------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_mid_run_exits_0_with_every_step_logged(sitl, tmp_path, signum):
    log_path = tmp_path / "truth.csv"
    s = sitl("--truth-log", str(log_path))  # the default scenario: an hour on the ground
    ctl = s.controller()
    ctl.fly(300)
    ctl.next_sensor()  # the 301st sample: step 300 has been taken and logged
    s.proc.send_signal(signum)
    assert s.wait() == 0
    rows = read_log(log_path)
    assert len(rows) == 300
    assert rows[-1]["t"] == pytest.approx(299 / RATE_HZ)


def test_a_silent_controller_gets_the_same_sample_resent_and_a_new_one_takes_over(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "0.2", "--truth-log", str(log_path))
    first = s.controller()
    first.fly(10)
    pending = first.next_sensor()  # not answered: the controller "crashed"
    resent = [first.next_sensor(), first.next_sensor()]
    assert [m.time_usec for m in resent] == [pending.time_usec] * 2 == [10 * STEP_US] * 2
    assert len({pending.get_seq(), *(m.get_seq() for m in resent)}) == 3  # fresh packets, same sample
    first.close()  # over TCP the plant takes the next connection once this one is gone
    restarted = s.controller()  # a new socket: the plant answers the latest sender
    samples = restarted.fly(90)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(10, 100)]
    rows = read_log(log_path)
    assert len(rows) == 100  # resends never advance time
    assert [r["t"] for r in rows] == pytest.approx([k / RATE_HZ for k in range(100)], abs=1e-12)


def test_answering_both_a_sample_and_its_resend_steps_once(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--duration", "0.1", "--truth-log", str(log_path))
    ctl = s.controller()
    ctl.fly(5)
    pending = ctl.next_sensor()
    resent = ctl.next_sensor()
    assert resent.time_usec == pending.time_usec
    ctl.answer(pending, OFF)
    ctl.answer(resent, OFF)
    samples = ctl.fly(50 - 6)
    assert s.wait() == 0
    assert [m.time_usec for m in samples] == [k * STEP_US for k in range(6, 50)]
    assert len(read_log(log_path)) == 50
    assert s.summary("duplicates") >= 1


def test_without_lockstep_time_runs_on_and_the_last_command_is_held(sitl, tmp_path):
    log_path = tmp_path / "truth.csv"
    s = sitl("--scenario", str(airborne_scenario(tmp_path, altitude_m=100.0, duration_s=3600.0)),
             "--no-lockstep", "--speed", "1", "--truth-log", str(log_path))
    ctl = s.controller()
    first = ctl.next_sensor()
    ctl.answer(first, (HOVER,) * 4)  # one command, then silence
    samples = [first] + [ctl.next_sensor() for _ in range(RATE_HZ)]
    s.proc.send_signal(signal.SIGTERM)
    assert s.wait() == 0
    times = [m.time_usec for m in samples]
    assert times == list(range(times[0], times[0] + STEP_US * len(times), STEP_US))
    rows = read_log(log_path)
    assert len(rows) >= RATE_HZ
    assert (rows[-1]["m1"], rows[-1]["m4"], rows[-1]["armed"]) == (f32(HOVER), f32(HOVER), 1)
