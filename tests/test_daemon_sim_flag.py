"""``python -m autopilot --sim``: the sim link's transport and address, checked at parse time (exit 2)."""

from __future__ import annotations

import pytest

from autopilot.daemon.cli import SimAddress, build_parser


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
