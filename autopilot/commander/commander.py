"""The vehicle's state machine: arming, commands, mode changes, failsafes and the control step; owns the flight core.

Pure: every input arrives as a call with the times it needs (sensor time from HIL_SENSOR.time_usec
for control and IMU timers, wall time for link timers so `--speed 0` runs do not trip them), every
output is a return value or an event in ``events``; the daemon glue translates MAVLink to these calls and
back. Mode flying, flip supervision, link timers, failsafes, pre-arm checks and landed detection live in
their own modules of autopilot/commander; this one decides what their findings do.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

from autopilot.commander.arming import arming_refusal
from autopilot.commander.config import CommanderConfig
from autopilot.commander.failsafes import Failsafes
from autopilot.commander.flip_supervisor import FlipSupervisor
from autopilot.commander.input_watch import LinkWatch
from autopilot.commander.land_detector import landed_state
from autopilot.commander.landing import HEIGHT_MODES, NO_HEIGHT, Landings
from autopilot.commander.mode_flight import ModeHolds, ModeStep, fly
from autopilot.commander.modes import OffboardSetpoint, Sticks
from autopilot.commander.types import ACCEPTED, CmdResult, Event
from autopilot.core.flight_core import CoreOutput, FlightCore, ImuInput, Setpoint
from autopilot.core.flip import FlipPhase
from autopilot.core.frames import q_to_euler
from autopilot.identity.mav_enums import LandedState, Result, Severity
from autopilot.identity.px4_modes import FlightMode

log = logging.getLogger(__name__)


AIRMODE_OFF_ALT_M = 0.5  # landing: below this the collective is never raised for torque


@dataclass
class Commander:
    core: FlightCore
    cfg: CommanderConfig
    mode: FlightMode = FlightMode.LOITER
    armed: bool = False
    landed: bool = True
    failsafe: str = ""  # "" none, else the reason
    events: list[Event] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._sp = Setpoint()
        self._last_sensor_t: float | None = None
        self._links = LinkWatch()
        self._home_z = 0.0
        self._holds = ModeHolds()
        self._offboard: OffboardSetpoint | None = None
        self._sticks = Sticks()
        self._flips = FlipSupervisor(self.emit)
        self._landings = Landings()
        self._armed_s = 0.0
        self._mode_t_s = 0.0
        self._takeoff_from_param = False  # takeoff_z_m from MIS_TAKEOFF_ALT: refresh it at the next step
        self._failsafes = Failsafes(self._links)
        self.last_output: CoreOutput | None = None

    def set_config(self, cfg: CommanderConfig) -> None:
        """New configuration (parameters changed), applied at a step boundary."""
        self.cfg = cfg

    # ----- helpers -----------------------------------------------------------------
    def emit(self, severity: Severity, text: str) -> None:
        """An event for the ground stations (STATUSTEXT, at most 50 characters) and the log."""
        log.log(logging.WARNING if severity <= Severity.WARNING else logging.INFO, "%s", text)
        self.events.append(Event(severity, text[:50]))

    def drain_events(self) -> list[Event]:
        ev, self.events = self.events, []
        return ev

    @property
    def setpoint(self) -> Setpoint:
        """The setpoint the core flew at the last step (refilled in place every step: read, do not keep)."""
        return self._sp

    @property
    def sensor_time_s(self) -> float | None:
        return self._last_sensor_t

    @property
    def altitude_m(self) -> float:
        """Estimated height above home (arming point), m."""
        return self._home_z - self.core.estimator.z_m

    @property
    def holds(self) -> ModeHolds:
        """What the modes hold (altitude, heading, takeoff target), NED z in m and rad."""
        return self._holds

    @property
    def flip_active(self) -> bool:
        return self._flips.active

    @property
    def flip_phase(self) -> FlipPhase | None:
        return self._flips.phase

    @property
    def landed_state(self) -> LandedState:
        return landed_state(self.landed, self.mode)

    def imu_fresh(self, wall_t: float) -> bool:
        return self._links.imu_fresh(wall_t, self.cfg.arm_imu_age_s)

    def offboard_stream_ok(self, wall_t: float) -> bool:
        return self._links.offboard_stream_ok(wall_t, self.cfg.offboard_loss_s)

    def enter_mode(self, mode: FlightMode, why: str = "") -> None:
        """Switch mode (commands, failsafes, the end of a takeoff or a flip): q_d and the holds re-anchored."""
        self._flips.on_mode_change()
        prev, self.mode = self.mode, mode
        self._mode_t_s = 0.0
        self.core.reanchor()
        self._holds.z_hold_m = self.core.estimator.z_m
        self._holds.yaw_sp_rad = q_to_euler(self.core.estimator.q)[2]
        if mode == FlightMode.TAKEOFF:
            # DO_SET_MODE AUTO.TAKEOFF climbs MIS_TAKEOFF_ALT above home; takeoff() may override.
            self._holds.takeoff_z_m = self._home_z - self.cfg.takeoff_alt_m
            self._takeoff_from_param = True
        if prev != mode:
            self.emit(Severity.INFO, f"Mode {mode.px4_name}{' (' + why + ')' if why else ''}")

    # ----- commands ----------------------------------------------------------------
    def arming_refusal(self, wall_t: float) -> str:
        """Why arming would be refused now ("" = the pre-arm checks pass; SYS_STATUS reports it)."""
        est = self.core.estimator
        return arming_refusal(self.cfg, self.imu_fresh(wall_t), est.q, self.failsafe, self.mode == FlightMode.OFFBOARD
                              and not self.offboard_stream_ok(wall_t), est.tilt_aligned)

    def arm(self, wall_t: float, force: bool = False) -> CmdResult:
        if self.armed:
            return ACCEPTED
        refusal = "" if force else self.arming_refusal(wall_t)
        if not refusal and not force and self.mode in HEIGHT_MODES and not self.core.estimator.height_valid:
            refusal = f"Arming denied: {self.mode.px4_name} needs a height source"
        if refusal:
            return CmdResult(Result.DENIED, refusal)
        self.armed = True
        self.failsafe = ""
        if self.landed:
            self.core.estimator.reset_vertical_to_baro()  # at rest: the flight starts from a clean state
        self._home_z = self.core.estimator.z_m
        self.core.reanchor(reset_controller=True)
        self.core.reset_motors((0.0, 0.0, 0.0, 0.0))
        self._holds.z_hold_m = self._home_z
        self._holds.yaw_sp_rad = q_to_euler(self.core.estimator.q)[2]
        self._landings.on_arm(self.landed)
        self._armed_s = 0.0
        self.emit(Severity.INFO, "Armed")
        return ACCEPTED

    def disarm(self, force: bool = False, reason: str = "") -> CmdResult:
        if not self.armed:
            return ACCEPTED
        if not self.landed and not force:
            return CmdResult(Result.DENIED, "Disarming denied: in air (force with 21196)")
        self.armed = False
        self._flips.on_disarm()
        self.emit(Severity.INFO if not reason else Severity.CRITICAL, f"Disarmed{': ' + reason if reason else ''}")
        return ACCEPTED

    def set_mode(self, mode: FlightMode, wall_t: float) -> CmdResult:
        if mode == FlightMode.OFFBOARD and not self.offboard_stream_ok(wall_t):
            return CmdResult(Result.DENIED, "Offboard denied: no setpoint stream")
        if mode == FlightMode.TAKEOFF and not self.armed:
            return CmdResult(Result.DENIED, "Takeoff denied: not armed")
        if mode in HEIGHT_MODES and not self.core.estimator.height_valid:
            return CmdResult(Result.DENIED, f"{mode.px4_name} denied: {NO_HEIGHT}")
        self._failsafes.cleared_by_mode_change(self)
        self.enter_mode(mode)
        return ACCEPTED

    def takeoff(self, altitude_m: float) -> CmdResult:
        if not self.armed:
            return CmdResult(Result.DENIED, "Takeoff denied: not armed")
        if not self.core.estimator.height_valid:
            return CmdResult(Result.DENIED, f"Takeoff denied: {NO_HEIGHT}")
        if not math.isfinite(altitude_m):  # MAVSDK sends NaN: MIS_TAKEOFF_ALT, which set_takeoff_altitude wrote
            self.enter_mode(FlightMode.TAKEOFF)  # resolved at the next step, once that PARAM_SET is applied
            return ACCEPTED
        if not 0.5 <= altitude_m <= 100.0:
            return CmdResult(Result.DENIED, f"Takeoff denied: altitude {altitude_m:.1f} m not in 0.5..100")
        self.enter_mode(FlightMode.TAKEOFF)
        self._holds.takeoff_z_m = self._home_z - altitude_m
        self._takeoff_from_param = False
        return ACCEPTED

    def land(self) -> CmdResult:
        if not self.core.estimator.height_valid:  # AUTO.LAND's descent rate is the height estimate's
            return CmdResult(Result.DENIED, f"Land denied: {NO_HEIGHT}")
        self.enter_mode(FlightMode.LAND)
        return ACCEPTED

    def flip(self, axis: int, turns: float, rate_max_rad_s: float, ramp_s: float,
             land_after: bool = False) -> CmdResult:
        """The onboard flip. During a takeoff it is queued and starts once the vehicle
        holds its altitude (sensor time), so a scripted arm-takeoff-flip-land flow runs
        entirely on simulation time and is deterministic in lockstep."""
        if not self.armed:
            return CmdResult(Result.DENIED, "Flip denied: disarmed")
        if self.failsafe:
            return CmdResult(Result.DENIED, f"Flip denied: failsafe ({self.failsafe})")
        if not self.core.estimator.height_valid:  # its elevation and recovery hold the height
            return CmdResult(Result.DENIED, f"Flip denied: {NO_HEIGHT}")
        return self._flips.command(self.cfg, axis, turns, rate_max_rad_s, ramp_s, land_after,
                                   self.mode == FlightMode.TAKEOFF, self._holds.takeoff_z_m, self._home_z,
                                   not (self.landed or self.mode == FlightMode.LAND), self.core.estimator,
                                   self.altitude_m)

    # ----- streams -----------------------------------------------------------------
    def on_offboard_setpoint(self, osp: OffboardSetpoint, wall_t: float) -> None:
        self._offboard = osp
        self._links.on_offboard(wall_t)

    def on_sticks(self, sticks: Sticks, wall_t: float) -> None:
        self._sticks = sticks
        self._links.on_sticks(wall_t)

    def on_gcs_heartbeat(self, wall_t: float) -> None:
        self._links.on_gcs(wall_t)

    def on_imu_sample(self, wall_t: float) -> None:
        """A sample arrived that is not stepped (the plant resent one): the IMU link is alive."""
        self._links.on_imu(wall_t)

    # ----- periodic ----------------------------------------------------------------
    def check_links(self, wall_t: float) -> None:
        """Wall-clock watchdogs: call often (telemetry tick); autopilot/commander/failsafes.py decides."""
        self._failsafes.check_links(self, wall_t)

    def step(self, imu: ImuInput, sensor_t_s: float, wall_t_s: float) -> CoreOutput:
        """One control step for one IMU sample; returns the core output (motor commands)."""
        cfg = self.cfg
        last = self._last_sensor_t
        dt = cfg.dt_nominal_s
        elapsed: float | None = None  # the sensor time since the last sample, when the step is clamped short of it
        if last is not None and self._failsafes.check_imu_gap(self, sensor_t_s - last):
            dt, elapsed = cfg.control_step(sensor_t_s - last)
        self._last_sensor_t = sensor_t_s
        self._links.on_imu(wall_t_s)
        self._failsafes.imu_flowing(self)
        if self.armed and self.mode == FlightMode.OFFBOARD:
            self._failsafes.check_offboard(self, wall_t_s)  # per step: detection within one control period
        if self.armed:
            self._flips.modelled_lag_s = self.core.modelled_lag_s  # for a flip's feed-forward preview
            self._flips.poll_queue(self.mode, self.core.estimator, self._holds.z_hold_m, self._home_z, cfg, dt)
            self._armed_s += dt
            if self._flips.land_due(self.mode, self._mode_t_s):
                self.enter_mode(FlightMode.LAND, "after flip")
        if self._takeoff_from_param:
            self._takeoff_from_param = False
            self._holds.takeoff_z_m = self._home_z - cfg.takeoff_alt_m
        sp = self._sp
        self._setpoint(sp, dt, elapsed, imu, wall_t_s)
        out = self.core.step(imu, sp, dt, elapsed)
        self._landings.check_height(self, self.core.estimator)
        self._landings.update(self, out, imu, sp, self.core.altitude.gains.thrust_min_mg * cfg.weight_n, dt)
        self._mode_t_s += dt
        self.last_output = out
        return out

    def _sticks_now(self, wall_t: float) -> Sticks:
        if self._links.sticks_lost(wall_t, self.cfg.sticks_loss_s):
            return Sticks(throttle=0.0 if self.mode in (FlightMode.STABILIZED, FlightMode.ACRO) else 0.5)
        return self._sticks

    def _setpoint(self, sp: Setpoint, dt: float, elapsed: float | None, imu: ImuInput, wall_t: float) -> None:
        est = self.core.estimator
        if not self.armed:
            self.core.reanchor()
            sp.motors_on = False
            return
        sp.motors_on = True
        sp.airmode = not self.landed and not (self.mode == FlightMode.LAND and self.altitude_m < AIRMODE_OFF_ALT_M)
        sp.clear_of_ground = not self.landed and self.altitude_m > AIRMODE_OFF_ALT_M
        if self._flips.active:
            done = self._flips.setpoint(sp, est, imu.gyro_rad_s, dt, elapsed)
            if done is not None:
                self.enter_mode(FlightMode.LOITER)
                self._holds.z_hold_m = done.z_hold_m
                self._flips.land_later(done, self._mode_t_s)
            return
        step = fly(sp, self.mode, self._holds, est, self._sticks_now(wall_t), self._offboard, self.landed,
                   self._armed_s, self.cfg, dt)
        if step is ModeStep.IDLE_ON_GROUND:
            self.core.altitude.reset()
        elif step is ModeStep.TAKEOFF_DONE:
            self.enter_mode(FlightMode.LOITER, "takeoff done")
            self._holds.z_hold_m = self._holds.takeoff_z_m
