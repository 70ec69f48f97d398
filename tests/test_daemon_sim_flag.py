"""``python -m autopilot --sim``: the sim link's transport and address, checked at parse time (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

from autopilot.daemon.cli import SimAddress, build_parser

import harness


@pytest.mark.parametrize("text, want", [
    ("tcp:127.0.0.1:4560", SimAddress("tcp", "127.0.0.1", 4560)),
    ("udp:127.0.0.1:14560", SimAddress("udp", "127.0.0.1", 14560)),
    ("tcp:localhost:4560", SimAddress("tcp", "127.0.0.1", 4560)),
    ("tcp:192.168.1.20:4561", SimAddress("tcp", "192.168.1.20", 4561)),
])
def test_sim_addresses_parse_to_transport_host_and_port(text: str, want: SimAddress) -> None:
    assert build_parser().parse_args(["--sim", text]).sim == want


@pytest.mark.parametrize("argv, message", [
    (["--sim", "serial:/dev/ttyUSB0:57600"], "expected udp:HOST:PORT or tcp:HOST:PORT"),
    (["--sim", "tcp:4560"], "expected udp:HOST:PORT or tcp:HOST:PORT"),
    (["--sim", "tcp:sim.example:4560"], "not an IPv4 address"),
    (["--sim", "tcp:127.0.0.1:0"], "port must be 1..65535"),
    (["--sim", "tcp:127.0.0.1:x"], "not a port number"),
    (["--sim", "tcp:127.0.0.1:4560", "--sim-port", "4560"], "not allowed with argument"),
])
def test_bad_sim_flags_exit_2_with_the_reason(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
                                              ) -> None:
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_without_sim_flags_the_link_is_udp_to_4560_as_before() -> None:
    args = build_parser().parse_args([])
    assert args.sim is None and args.sim_port is None  # main() makes it udp:127.0.0.1:4560


def test_sim_udp_address_flies_our_sitl_as_sim_port_does(tmp_path: Path) -> None:
    sitl, sim_port = harness.start_sitl(tmp_path)
    gcs_port = harness.free_udp_port()
    g = harness.Gcs(gcs_port)
    daemon = harness.Proc("daemon", ["-m", "autopilot", "--sim", f"udp:127.0.0.1:{sim_port}", "--gcs-port",
                                     str(gcs_port), "--api-port", str(harness.free_udp_port()), "--log-dir",
                                     str(tmp_path / "logs")], tmp_path / "daemon.log")
    try:
        g.wait_vehicle()  # IMU samples flow: the vehicle left BOOT
        assert g.arm().result == harness.mavutil.mavlink.MAV_RESULT_ACCEPTED
    finally:
        daemon.stop()
        sitl.stop()
        g.close()
    assert f"sim -> udp 127.0.0.1:{sim_port}" in daemon.log_path.read_text()
