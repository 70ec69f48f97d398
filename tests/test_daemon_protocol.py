"""The daemon at the protocol level: real SITL and daemon processes, real sockets on 127.0.0.1, lockstep.

The sim link runs over UDP and over TCP (``transport``: the SITL listens, the daemon connects, as PX4 does)."""

from __future__ import annotations

import csv
import math
import re
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

import harness

M = mavutil.mavlink
OFFBOARD = 6
AUTO, LOITER = 4, 3
HOVER_THRUST = 0.33
COM_OF_LOSS_T_S = 0.5
CONTROL_PERIOD_S = 0.002
SCHEDULING_SLACK_S = 0.010  # the daemon's own clock stamps both events; this covers one OS wake-up


def write_scenario(tmp: Path, name: str, body: str) -> Path:
    p = tmp / f"{name}.yaml"
    p.write_text(f"name: {name}\nduration_s: 3600\nvehicle: {harness.REPO / 'config' / 'vehicle_ideal.yaml'}\n"
                 f"controller_config: {harness.REPO / 'config' / 'controller.yaml'}\n{body}")
    return p


def read_truth(path: Path) -> list[dict[str, float]]:
    with path.open() as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def roll_deg(row: dict[str, float]) -> float:
    w, x, y, z = row["qw"], row["qx"], row["qy"], row["qz"]
    return math.degrees(math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))


def take_off(g: harness.Gcs, alt_m: float = 5.0) -> None:
    assert g.arm().result == M.MAV_RESULT_ACCEPTED
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m).result == M.MAV_RESULT_ACCEPTED
    g.recv("HEARTBEAT", timeout_s=60, cond=lambda m: m.get_srcComponent() == 1
           and (m.custom_mode >> 16) & 0xFF == AUTO and m.custom_mode >> 24 == LOITER)


TRANSPORTS = pytest.mark.parametrize("transport", ["udp", "tcp"])


@TRANSPORTS
def test_heartbeats_flow_both_ways_with_a_px4_identity(tmp_path: Path, transport: str) -> None:
    with harness.stack(tmp_path, transport=transport) as s:
        hb = s.gcs.wait_vehicle()
        assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, 1)
        assert hb.type == M.MAV_TYPE_QUADROTOR and hb.autopilot == M.MAV_AUTOPILOT_PX4
        assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        s.gcs.heartbeat()
        time.sleep(0.5)
    seen = {(m.get_type(), m.get_srcSystem()) for m in harness.read_tlog(s.log_dir / "gcs.tlog")}
    assert ("HEARTBEAT", 255) in seen, "the daemon logged no heartbeat from the GCS"
    assert "peer" in s.sitl.stderr(), "the SITL never heard the daemon"


@TRANSPORTS
def test_arming_is_accepted_when_level_and_refused_with_a_reason_when_tilted(tmp_path: Path, transport: str) -> None:
    with harness.stack(tmp_path, transport=transport) as s:
        s.gcs.wait_vehicle()
        assert s.gcs.arm().result == M.MAV_RESULT_ACCEPTED
        s.gcs.recv("HEARTBEAT", cond=lambda m: m.get_srcComponent() == 1 and m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        assert s.gcs.arm(False).result == M.MAV_RESULT_ACCEPTED
    tilted = write_scenario(tmp_path, "tilted", "start: {airborne: false, attitude_deg: [40, 0, 0]}\n")
    (tmp_path / "tilted_run").mkdir()
    with harness.stack(tmp_path / "tilted_run", scenario=tilted, transport=transport) as s:
        s.gcs.wait_vehicle()
        ack = s.gcs.arm()
        assert ack.result == M.MAV_RESULT_DENIED
        text = s.gcs.recv("STATUSTEXT", cond=lambda m: "Arming denied" in m.text).text
        assert "tilted" in text


@TRANSPORTS
def test_arming_without_imu_is_refused(tmp_path: Path, transport: str) -> None:
    gcs_port, api_port = harness.free_udp_port(), harness.free_udp_port()
    g = harness.Gcs(gcs_port)
    daemon = harness.start_daemon(tmp_path, harness.free_tcp_port(), gcs_port, api_port, transport=transport)
    try:
        assert g.wait_vehicle(ready=False).system_status == M.MAV_STATE_BOOT
        assert g.arm().result == M.MAV_RESULT_DENIED
        assert any("no fresh IMU" in t for t in g.statustexts) or "no fresh IMU" in g.recv(
            "STATUSTEXT", cond=lambda m: "IMU" in m.text).text
    finally:
        daemon.stop()
        g.close()


@TRANSPORTS
def test_offboard_needs_a_setpoint_stream_and_losing_it_triggers_the_failsafe(tmp_path: Path, transport: str) -> None:
    with harness.stack(tmp_path, speed=1.0, transport=transport) as s:
        g = s.gcs
        g.wait_vehicle()
        take_off(g)
        ack = g.set_mode(OFFBOARD)
        assert ack.result == M.MAV_RESULT_DENIED
        assert "no setpoint stream" in g.recv("STATUSTEXT", cond=lambda m: "Offboard" in m.text).text
        for _ in range(30):
            g.rates(0.0, 0.0, 0.0, HOVER_THRUST)
            time.sleep(0.02)
        assert g.set_mode(OFFBOARD).result == M.MAV_RESULT_ACCEPTED
        for _ in range(25):
            g.rates(0.0, 0.0, 0.0, HOVER_THRUST)
            time.sleep(0.02)
        g.recv("STATUSTEXT", timeout_s=10, cond=lambda m: "offboard setpoints lost" in m.text)
        g.recv("HEARTBEAT", cond=lambda m: m.get_srcComponent() == 1 and m.custom_mode >> 24 == LOITER)
    # Both instants stamped by the daemon's clock in its GCS tlog.
    last_sp = failsafe = None
    for m in harness.read_tlog(s.log_dir / "gcs.tlog"):
        if m.get_type() == "SET_ATTITUDE_TARGET":
            last_sp = m._timestamp
        elif m.get_type() == "STATUSTEXT" and "offboard setpoints lost" in m.text and failsafe is None:
            failsafe = m._timestamp
    assert last_sp is not None and failsafe is not None
    delay = failsafe - last_sp
    assert COM_OF_LOSS_T_S <= delay <= COM_OF_LOSS_T_S + CONTROL_PERIOD_S + SCHEDULING_SLACK_S, delay


def read_flight_record(path: Path) -> list[dict[str, float]]:
    with path.open() as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


@TRANSPORTS
def test_a_quarter_turn_of_roll_rate_through_the_protocol_ends_at_90_degrees(tmp_path: Path, transport: str) -> None:
    """From hover, pi/2 rad/s of roll for 1 s (vehicle time) then zero ends within 3 deg of 90 deg.

    The GCS paces the stream on the vehicle's clock (ATTITUDE_QUATERNION time_boot_ms is sim
    time), at half real time; the exact command the daemon applied is in its flight record,
    and the attitude must end within 3 deg of that command's integral as well.
    """
    with harness.stack(tmp_path, speed=0.5, transport=transport) as s:
        g = s.gcs
        g.wait_vehicle()
        take_off(g)
        g.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 5000)
        for _ in range(20):
            g.rates(0.0, 0.0, 0.0, HOVER_THRUST)
            time.sleep(0.01)
        assert g.set_mode(OFFBOARD).result == M.MAV_RESULT_ACCEPTED
        t0 = g.recv("ATTITUDE_QUATERNION").time_boot_ms
        while True:  # stream on the vehicle's own clock (sim time), not the test's
            g.rates(math.pi / 2, 0.0, 0.0, HOVER_THRUST)
            m = g.recv("ATTITUDE_QUATERNION")
            if m.time_boot_ms - t0 >= 1000:
                break
        t1 = m.time_boot_ms
        while m.time_boot_ms - t1 < 1000:
            g.rates(0.0, 0.0, 0.0, HOVER_THRUST)
            m = g.recv("ATTITUDE_QUATERNION")
    rows = read_truth(s.truth_log)
    final = next(r for r in rows if r["t"] >= (t1 + 500) / 1000.0)
    record = read_flight_record(s.log_dir / "flight_record.csv")
    dt = record[1]["t_s"] - record[0]["t_s"]
    commanded_deg = math.degrees(sum(r["wdx"] for r in record) * dt)
    assert abs(roll_deg(final) - commanded_deg) < 3.0, (roll_deg(final), commanded_deg)
    assert abs(roll_deg(final) - 90.0) < 3.0, roll_deg(final)


def _daemon_ports(stderr: str) -> dict[str, int]:
    m = re.search(r"local ports sim (\d+) gcs (\d+) api (\d+)", stderr)
    assert m, stderr
    return {"sim": int(m[1]), "gcs": int(m[2]), "api": int(m[3])}


@pytest.mark.parametrize("seed", [7])
@TRANSPORTS
def test_garbage_and_hostile_input_never_crash_the_daemon_or_reach_the_motors(tmp_path: Path, seed: int,
                                                                             transport: str) -> None:
    import random
    import socket

    rng = random.Random(seed)
    # Over TCP the daemon is the client: nobody but the simulator it connected to reaches its sim link.
    targets = ["gcs", "api", "sim"] if transport == "udp" else ["gcs", "api"]
    with harness.stack(tmp_path, transport=transport) as s:
        g = s.gcs
        g.wait_vehicle()
        take_off(g)
        ports = _daemon_ports(s.daemon.stderr())
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
        valid = [
            M.MAVLink_set_attitude_target_message(0, 1, 1, 128, [1, 0, 0, 0], math.nan, 0, 0, 0.5),
            M.MAVLink_set_attitude_target_message(0, 1, 1, 128, [1, 0, 0, 0], math.inf, 0, 0, 0.5),
            M.MAVLink_set_attitude_target_message(0, 1, 1, 0, [math.nan, 0, 0, 0], 0, 0, 0, 0.5),
            M.MAVLink_set_attitude_target_message(0, 1, 1, 128, [1, 0, 0, 0], 0, 0, 0, 7.0),
            M.MAVLink_command_long_message(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, math.nan, 0, 0, 0, 0, 0, 0),
            M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, math.inf, 1e30, -5, 0, 0, 0, 0),
            M.MAVLink_command_long_message(2, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 21196, 0, 0, 0, 0, 0),
            M.MAVLink_param_set_message(1, 1, b"ADRC_LAMBDA", math.nan, M.MAV_PARAM_TYPE_REAL32),
            M.MAVLink_param_set_message(1, 1, b"ADRC_LAMBDA", 1e9, M.MAV_PARAM_TYPE_REAL32),
            M.MAVLink_manual_control_message(1, 32767, -32768, 32767, 0, 0),
            M.MAVLink_hil_sensor_message(10**12, math.nan, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),
        ]
        frames = [m.pack(mav) for m in valid]
        for i in range(3000):
            kind = rng.random()
            if kind < 0.4:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
            elif kind < 0.7:
                f = rng.choice(frames)
                data = f[: rng.randrange(1, len(f))]
            else:
                data = rng.choice(frames)
            sock.sendto(data, ("127.0.0.1", ports[rng.choice(targets)]))
            if i % 200 == 0:
                time.sleep(0.01)
        sock.close()
        g.heartbeat()
        hb = g.recv("HEARTBEAT", cond=lambda m: m.get_srcComponent() == 1)
        assert hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, "a hostile frame disarmed the vehicle"
        status = g.recv("SYS_STATUS")
        assert status.errors_comm > 0
        assert s.daemon.p.poll() is None
    assert s.daemon.p.returncode == 0
    rows = read_truth(s.truth_log)
    assert all(all(math.isfinite(v) for v in r.values()) for r in rows)
    assert all(0.0 <= r[f"m{i}"] <= 1.0 for r in rows for i in range(1, 5))
    assert rows[-1]["z"] < -4.0, "the vehicle did not keep hovering through the barrage"
    assert "non-finite commands 0" in s.sitl.stderr()


def test_over_tcp_the_daemon_waits_for_a_simulator_started_after_it(tmp_path: Path) -> None:
    """PX4's order does not matter: the daemon retries until the simulator listens, then flies it."""
    sim_port, gcs_port = harness.free_tcp_port(), harness.free_udp_port()
    g = harness.Gcs(gcs_port)
    daemon = harness.start_daemon(tmp_path, sim_port, gcs_port, harness.free_udp_port(), transport="tcp")
    sitl = None
    try:
        daemon.wait_log(f"Waiting for simulator to accept connection on TCP port {sim_port}")
        sitl, _ = harness.start_sitl(tmp_path, transport="tcp", extra=["--port", str(sim_port)])
        daemon.wait_log(f"Simulator connected on TCP port {sim_port}")
        g.wait_vehicle()  # a fresh IMU stream: the vehicle leaves BOOT
        assert g.arm().result == M.MAV_RESULT_ACCEPTED
    finally:
        if sitl is not None:
            sitl.stop()
        daemon.stop()
        g.close()
