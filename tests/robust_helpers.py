"""An in-process vehicle for property tests: the daemon's commander, handler and parameters on the SITL's plant.

No sockets, no processes: ``Flying`` holds what the daemon holds between
datagrams (commander and core, parameter registry) and the plant's state,
all on one simulated clock (wall time = simulated time, so link timers
behave as at real-time speed). ``snapshot(mode)`` flies once to a hover (and
into OFFBOARD or ACRO) and is copied per example, which is cheap.
"""

from __future__ import annotations

import copy
import math
from functools import cache
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.commander import Commander
from autopilot.commander.modes import OffboardKind, OffboardSetpoint, Sticks
from autopilot.core.flight_core import ImuInput
from autopilot.identity.px4_modes import FlightMode
from autopilot.mavlink.command_handler import GcsHandler
from autopilot.mavlink.param_protocol import ParamService
from autopilot.mavlink.telemetry import Schedule, TelemetryBuilder
from autopilot.params.bind import apply_param_changes, build_flight_core, commander_config
from autopilot.params.controller import load_controller_config
from autopilot.params.defs import PARAM_DEFS
from autopilot.params.registry import ParamRegistry
from autopilot.params.vehicle_file import load_vehicle
from sitl.server.config import ServeConfig
from sitl.server.plant_setup import plant_from_config

M = mavlink
REPO = Path(__file__).resolve().parent.parent
HOVER_THRUST = 0.33


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t


class Flying:
    def __init__(self) -> None:
        self.controller = load_controller_config(REPO / "config" / "controller.yaml")
        self.vehicle = load_vehicle(REPO / "config" / "vehicle.yaml")
        self.params = ParamRegistry(PARAM_DEFS)
        core = build_flight_core(self.params, self.controller, self.vehicle)
        self.cmd = Commander(core, commander_config(self.params, self.vehicle, self.controller.rate_hz))
        self.plant = plant_from_config(ServeConfig(seed=1))
        self.clock = Clock()
        self.version = self.params.version
        self.motors: list[tuple[float, ...]] = []
        self.bind()

    def bind(self) -> None:
        """(Re)build what refers to the commander: after a copy, these must point at the copy."""
        self.telemetry = TelemetryBuilder(self.cmd, 0.0, lambda: (0, 0))
        self.handler = GcsHandler(self.cmd, ParamService(self.params, 1, 1), self.telemetry, lambda: None,
                                  clock=self.clock.now)
        self.schedule = Schedule()

    def copy(self) -> Flying:
        other = copy.copy(self)
        other.params, other.cmd, other.plant, other.clock = copy.deepcopy((self.params, self.cmd, self.plant,
                                                                           self.clock))
        other.motors = []
        other.bind()
        return other

    def step(self, n: int = 1, feed: Any = None) -> None:
        """``n`` control steps on the plant; ``feed(self)`` before each (setpoint streams)."""
        p, c = self.plant, self.cmd
        for _ in range(n):
            if feed is not None:
                feed(self)
            if self.params.version != self.version:
                self.version = self.params.version
                apply_param_changes(self.params, c, self.controller, self.vehicle)
            s = p.sample()
            self.clock.t = p.t_s
            out = c.step(ImuInput(s.gyro_rad_s, s.accel_m_s2, s.baro_alt_m), p.t_s, p.t_s)
            c.check_links(p.t_s)
            motors = tuple(out.motor_cmd) if c.armed and out.valid else (0.0, 0.0, 0.0, 0.0)
            self.motors.append(motors)
            p.advance(motors)  # type: ignore[arg-type]

    def handle(self, msg: Any) -> list[Any]:
        return self.handler.handle(msg, self.schedule)


def offboard_feed(v: Flying) -> None:
    v.cmd.on_offboard_setpoint(OffboardSetpoint(OffboardKind.RATES, rate_rad_s=(0.0, 0.0, 0.0),
                                                thrust=HOVER_THRUST), v.clock.t)


def sticks_feed(v: Flying) -> None:
    v.cmd.on_sticks(Sticks(roll=0.0, pitch=0.0, throttle=HOVER_THRUST, yaw=0.0), v.clock.t)


@cache
def snapshot(mode: str) -> Flying:
    """A vehicle hovering at 3 m in LOITER, or in OFFBOARD / ACRO with its stream flowing."""
    v = Flying()
    v.step(50)
    for _ in range(500):  # as a ground station waits for "ready to arm": the tilt estimate aligns first
        if not v.cmd.arming_refusal(v.clock.t):
            break
        v.step()
    assert v.cmd.arm(v.clock.t).ok
    assert v.cmd.takeoff(3.0).ok
    for _ in range(4000):
        v.step(10)
        if v.cmd.mode == FlightMode.LOITER:
            break
    assert v.cmd.mode == FlightMode.LOITER and v.cmd.altitude_m > 2.5
    if mode == "offboard":
        v.step(20, offboard_feed)
        assert v.cmd.set_mode(FlightMode.OFFBOARD, v.clock.t).ok
        v.step(20, offboard_feed)
    elif mode == "acro":
        v.step(20, sticks_feed)
        assert v.cmd.set_mode(FlightMode.ACRO, v.clock.t).ok
        v.step(20, sticks_feed)
    v.motors = []
    return v


FEEDS = {"loiter": None, "offboard": offboard_feed, "acro": sticks_feed}


def finite_state(v: Flying) -> list[str]:
    """Names of commander/core values that are not finite (empty when all are)."""
    c = v.cmd
    est = c.core.estimator
    h = c.holds
    values: dict[str, Any] = {"q": est.q, "z": est.z_m, "vz": est.vz_m_s, "altitude": c.altitude_m,
                              "z_hold": h.z_hold_m, "yaw_sp": h.yaw_sp_rad, "takeoff_z": h.takeoff_z_m,
                              "q_d": c.core.reference.q_d, "w_d": c.core.reference.rate_d_rad_s,
                              "zeta": c.core.controller.zeta_hat_nm}
    sp = c.setpoint
    values.update(sp_rate=sp.rate_rad_s, sp_q=sp.q_target, sp_thrust=sp.thrust_n, sp_z=sp.z_sp_m,
                  sp_vz=sp.vz_sp_m_s)
    bad = []
    for name, val in values.items():
        xs = val if isinstance(val, (tuple, list)) else (val,)
        if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in xs):
            bad.append(f"{name}={val!r}")
    return bad
