"""What the commander lets fly without a height source, and what it does when the source stops in flight
(autopilot/commander/commander.py, HEIGHT_MODES): the pure commander, fed samples by the test."""

from __future__ import annotations

from pathlib import Path

from autopilot.commander.commander import Commander
from autopilot.core.flight_core import ImuInput
from autopilot.identity.mav_enums import Result
from autopilot.identity.px4_modes import FlightMode
from autopilot.params.bind import build_flight_core, commander_config
from autopilot.params.controller import load_controller_config
from autopilot.params.defs import PARAM_DEFS
from autopilot.params.registry import ParamRegistry
from autopilot.params.vehicle_file import load_vehicle

REPO = Path(__file__).resolve().parent.parent
G = 9.81
DT = 0.004
GPS_EVERY = 25  # 10 Hz
LEVEL = (0.0, 0.0, -G)
ZERO = (0.0, 0.0, 0.0)


class Bench:
    def __init__(self) -> None:
        controller = load_controller_config(REPO / "config" / "controller.yaml")
        vehicle = load_vehicle(REPO / "config" / "vehicle_px4_sih.yaml")
        params = ParamRegistry(PARAM_DEFS)
        self.cmd = Commander(build_flight_core(params, controller, vehicle),
                             commander_config(params, vehicle, controller.rate_hz))
        self.t = 0.0
        self.k = 0

    def run(self, seconds: float, gps_m: float | None) -> None:
        for _ in range(round(seconds / DT)):
            fix = gps_m if gps_m is not None and self.k % GPS_EVERY == 0 else None
            self.cmd.step(ImuInput(ZERO, LEVEL, None, None, fix), self.t, self.t)
            self.t += DT
            self.k += 1

    def texts(self) -> list[str]:
        return [e.text for e in self.cmd.drain_events()]


def test_without_a_height_source_height_modes_are_refused_and_acro_arms() -> None:
    b = Bench()
    b.run(3.0, None)
    r = b.cmd.arm(b.t)
    assert (r.result, r.reason) == (Result.DENIED, "Arming denied: AUTO.LOITER needs a height source")
    assert b.cmd.set_mode(FlightMode.ALTCTL, b.t).result == Result.DENIED
    assert b.cmd.set_mode(FlightMode.ACRO, b.t).result == Result.ACCEPTED
    assert b.cmd.arm(b.t).result == Result.ACCEPTED
    r = b.cmd.takeoff(3.0)
    assert (r.result, r.reason) == (Result.DENIED, "Takeoff denied: no height source")
    assert b.cmd.land().result == Result.DENIED
    assert b.cmd.flip(0, 1.0, 10.0, 0.4).result == Result.DENIED


def test_gps_height_lets_a_takeoff_fly_and_its_loss_in_flight_lands() -> None:
    b = Bench()
    b.run(3.0, 0.0)
    assert b.cmd.arm(b.t).result == Result.ACCEPTED
    assert b.cmd.takeoff(3.0).result == Result.ACCEPTED
    b.run(2.0, 0.0)  # spool-up, then the climb's thrust: in the air (the level 1 g samples say nothing else)
    assert not b.cmd.landed and b.cmd.mode == FlightMode.TAKEOFF
    b.texts()
    b.run(1.5, None)
    assert b.cmd.mode == FlightMode.LAND
    assert "Failsafe: height source lost, landing" in b.texts()
