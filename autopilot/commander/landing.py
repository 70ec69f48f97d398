"""What the land detector's findings and the height source do to the vehicle: landed, the "Landed" event,
disarming, the height checks' events and the landing when the height source stops in flight.

Owns the land detector (autopilot/commander/land_detector.py) and the timers around it: whether the
vehicle has flown since arming and how long it has rested since (COM_DISARM_LAND, PX4's: in any mode,
once it has flown; AUTO.LAND disarms at touchdown), and the estimator's height resets already said. The
commander calls it once per control step and acts through the ``Vehicle`` interface, as for the failsafes.
"""

from __future__ import annotations

from autopilot.commander.failsafes import Vehicle
from autopilot.commander.land_detector import LandDetector, Landing
from autopilot.core.estimator import Estimator
from autopilot.core.flight_core import CoreOutput, ImuInput, Setpoint, ThrustKind
from autopilot.identity.mav_enums import Severity
from autopilot.identity.px4_modes import FlightMode

# Modes that fly on the height estimate (its altitude or climb-rate loop): refused without a height source.
# ACRO, STABILIZED and OFFBOARD fly the thrust they are given.
HEIGHT_MODES = (FlightMode.LOITER, FlightMode.ALTCTL, FlightMode.TAKEOFF, FlightMode.LAND)
NO_HEIGHT = "no height source"  # neither a barometer nor GPS altitude arriving (STATUSTEXT: 50 chars)
DESCENT_VZ_M_S = 0.3  # PX4's DESCENT_TRAJECTORY_VZ_THRESHOLD: a climb-rate setpoint down faster than this


class Landings:
    def __init__(self) -> None:
        self.detector = LandDetector()
        self._flown = False  # in the air since arming
        self._landed_s = 0.0  # armed on the ground since the last touchdown
        self._height_resets = 0  # the estimator's resets already said
        self._height_lost = False  # the in-flight loss has been acted on

    def on_arm(self, landed: bool) -> None:
        self.detector.reset(landed)
        self._flown = self._height_lost = False

    def check_height(self, v: Vehicle, est: Estimator) -> None:
        """Say when the estimator reset the vertical channel (its innovation check); land when the height
        source stops in flight in a mode that flies on it."""
        h = est.height
        if h.resets != self._height_resets:
            self._height_resets = h.resets
            v.emit(Severity.CRITICAL, f"Height estimate reset: innovation {h.last_innovation_m:.1f} m")
        if not v.armed or v.landed or h.valid or v.mode not in HEIGHT_MODES or self._height_lost:
            return
        # PX4 descends when its height is gone; AUTO.LAND's descent rate then runs on the accelerometer's
        # vertical speed alone, good for the seconds it takes, and the land detector does not need it.
        self._height_lost = True
        v.emit(Severity.CRITICAL, "Failsafe: height source lost, landing")
        if v.mode != FlightMode.LAND:
            v.enter_mode(FlightMode.LAND, "height lost")

    def update(self, v: Vehicle, out: CoreOutput, imu: ImuInput, sp: Setpoint, least_n: float, dt: float) -> None:
        """One step of land detection on what the core was asked (``sp``) and gave (``out``); ``least_n`` the
        altitude hold's least collective (MPC_THR_MIN), the land detector's thrust scale with the weight."""
        cfg = v.cfg
        descending = v.mode == FlightMode.LAND or (sp.thrust is ThrustKind.VELOCITY
                                                   and sp.vz_sp_m_s > DESCENT_VZ_M_S)
        change = self.detector.update(v.landed, v.armed, v.mode, descending, out.thrust_sp_n, cfg.weight_n,
                                      least_n, imu.accel_m_s2, imu.gyro_rad_s, cfg.gravity_m_s2, dt)
        if change is Landing.LIFTOFF:
            v.landed = False
            self._flown = True
        elif change is Landing.AT_REST:
            v.landed = True
        elif change is Landing.TOUCHDOWN:
            v.landed = True
            self._landed_s = 0.0
            v.emit(Severity.INFO, "Landed")
            if v.mode == FlightMode.LAND:
                v.disarm()
        elif v.armed and v.landed and self._flown and cfg.disarm_land_s > 0.0:
            self._landed_s += dt
            if self._landed_s >= cfg.disarm_land_s:
                v.emit(Severity.INFO, f"Auto disarm: landed {cfg.disarm_land_s:g} s (COM_DISARM_LAND)")
                v.disarm()
