"""The daemon's sim link against a plant played by the test: MAVLink 1 and signed HIL_SENSORs step the loop.

A real daemon process, a raw socket as the plant (UDP, or a TCP listener the
daemon connects to, as PX4 connects to a simulator), pymavlink to encode the
plant's frames in each wire form a third-party simulator may use. A sample
stepped the loop when the daemon answers it with a HIL_ACTUATOR_CONTROLS of
the same time_usec; what it refused is in its links.json at exit.
"""

from __future__ import annotations

import json
import os
import socket
from collections import deque
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

import harness

M = mavlink
STEP_US = 2000
KEY = bytes(range(1, 33))
ACCEL_FIELDS = 0x1FF | (1 << 9) | (1 << 11) | (1 << 12)


class Plant:
    """The simulator's side: UDP bound to a port, or a TCP listener; frames parsed as one stream."""

    def __init__(self, transport: str) -> None:
        self.tcp = transport == "tcp"
        kind = socket.SOCK_STREAM if self.tcp else socket.SOCK_DGRAM
        self.sock = socket.socket(socket.AF_INET, kind)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(harness.TIMEOUT_S)
        self.port = self.sock.getsockname()[1]
        if self.tcp:
            self.sock.listen(1)
        self.conn: socket.socket | None = None
        self.peer: tuple[str, int] | None = None
        self.parser = M.MAVLink(None)
        self.parsed: deque[M.MAVLink_message] = deque()

    def wait_daemon(self) -> None:
        """Over TCP the daemon connects; over UDP its 1 Hz heartbeat names its address."""
        if self.tcp:
            self.conn, _ = self.sock.accept()
            self.conn.settimeout(harness.TIMEOUT_S)
        else:
            _, self.peer = self.sock.recvfrom(4096)

    def send(self, frame: bytes) -> None:
        if self.conn is not None:
            self.conn.sendall(frame)
        else:
            self.sock.sendto(frame, self.peer)

    def next_answer(self) -> M.MAVLink_message:
        while True:
            while not self.parsed:
                data = self.conn.recv(65536) if self.conn is not None else self.sock.recv(4096)
                assert data, "the daemon closed the connection"
                self.parsed.extend(self.parser.parse_buffer(data) or [])
            m = self.parsed.popleft()
            if m.get_type() == "HIL_ACTUATOR_CONTROLS":
                return m

    def close(self) -> None:
        for s in (self.conn, self.sock):
            if s is not None:
                s.close()


def sensor(k: int) -> M.MAVLink_hil_sensor_message:
    """At rest and level: specific force (0, 0, -g)."""
    return M.MAVLink_hil_sensor_message(k * STEP_US, 0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.2, 0.0, 0.4, 1013.25, 0.0,
                                        0.0, 15.0, ACCEL_FIELDS, 0)


def pack(msg: M.MAVLink_message, form: str, seq: int) -> bytes:
    mav = M.MAVLink(None, 1, 51)
    mav.seq = seq & 0xFF
    if form == "mavlink1":
        return bytes(msg.pack(mav, force_mavlink1=True))
    if form in ("signed", "signed with another key"):
        mav.signing.secret_key = KEY if form == "signed" else bytes(reversed(KEY))
        mav.signing.sign_outgoing = True
        mav.signing.timestamp = 1 + seq
    return bytes(msg.pack(mav))


def run_daemon(tmp_path: Path, transport: str, extra: list[str] | None = None):
    plant = Plant(transport)
    gcs_port = harness.free_udp_port()
    daemon = harness.start_daemon(tmp_path, plant.port, gcs_port, harness.free_udp_port(), extra,
                                  transport=transport)
    return plant, daemon


def links_json(tmp_path: Path) -> dict:
    return json.loads((tmp_path / "daemon_logs" / "links.json").read_text())


@pytest.mark.parametrize("transport", ["udp", "tcp"])
@pytest.mark.parametrize("form", ["mavlink1", "signed"])
def test_mavlink1_and_signed_hil_sensors_step_the_loop(tmp_path: Path, transport: str, form: str) -> None:
    plant, daemon = run_daemon(tmp_path, transport)
    try:
        plant.wait_daemon()
        for k in range(50):
            plant.send(pack(sensor(k), form, k))
            assert plant.next_answer().time_usec == k * STEP_US  # answered: this sample stepped the loop
    finally:
        assert daemon.stop() == 0
        plant.close()
    stats = links_json(tmp_path)
    assert stats["steps"] == 50
    assert stats["links"]["sim"]["rejected"] == 0
    assert stats["plant_mavlink1" if form == "mavlink1" else "plant_signed"] == 50
    assert (stats["sim_tcp"] is None) == (transport == "udp")
    said = "sends MAVLink 1" if form == "mavlink1" else "signs its frames and no signing key is set"
    assert said in daemon.log_path.read_text()


def test_with_a_key_badly_signed_samples_are_refused_with_a_reason_and_good_ones_step(tmp_path: Path) -> None:
    key_file = tmp_path / "key"
    key_file.write_bytes(KEY)
    os.chmod(key_file, 0o600)
    plant, daemon = run_daemon(tmp_path, "tcp", ["--signing-key", str(key_file)])
    try:
        plant.wait_daemon()
        for k in range(20):
            plant.send(pack(sensor(2 * k), "signed with another key", 2 * k))  # refused: never answered
            plant.send(pack(sensor(2 * k + 1), "signed", 2 * k + 1))
            assert plant.next_answer().time_usec == (2 * k + 1) * STEP_US
    finally:
        assert daemon.stop() == 0
        plant.close()
    stats = links_json(tmp_path)
    assert stats["steps"] == 20
    assert stats["links"]["sim"]["reasons"] == {"bad signature from the plant": 20}
    assert "bad signature from the plant" in daemon.log_path.read_text()


def test_a_tcp_peer_that_hangs_up_without_a_frame_is_retried_and_said_once(tmp_path: Path) -> None:
    """Something else on the simulator's port (here: accepts, says junk, hangs up): retried, one warning."""
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.bind(("127.0.0.1", 0))
    listener.listen(4)
    listener.settimeout(harness.TIMEOUT_S)
    daemon = harness.start_daemon(tmp_path, listener.getsockname()[1], harness.free_udp_port(),
                                  harness.free_udp_port(), transport="tcp")
    try:
        for _ in range(4):
            conn, _ = listener.accept()
            conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")
            conn.close()
    finally:
        assert daemon.stop() == 0
        listener.close()
    log = daemon.log_path.read_text()
    assert log.count("accepted and closed without a MAVLink frame") == 1, log
    assert "Traceback" not in log
    assert links_json(tmp_path)["links"]["sim"]["rejected"] >= 3  # the junk of each hang-up before the last, counted


def test_a_sample_without_gyro_bits_is_answered_but_never_steps_and_says_why(tmp_path: Path) -> None:
    """fields_updated decides what is fused (PX4's simulator module publishes only the flagged sensors): a
    sample that does not flag its gyro cannot drive the rate loop. It is still answered (a lockstep plant
    waits for it), holding the command, and counted with its reason."""
    no_gyro = ACCEL_FIELDS & ~(0b111 << 3)
    plant, daemon = run_daemon(tmp_path, "udp")
    try:
        plant.wait_daemon()
        for k in range(20):
            msg = sensor(k)
            if k % 2:
                msg.fields_updated = no_gyro
            plant.send(pack(msg, "mavlink2", k))
            assert plant.next_answer().time_usec == k * STEP_US
    finally:
        assert daemon.stop() == 0
        plant.close()
    stats = links_json(tmp_path)
    assert stats["steps"] == 10
    assert stats["links"]["sim"]["reasons"] == {"HIL_SENSOR without gyro and accelerometer": 10}
