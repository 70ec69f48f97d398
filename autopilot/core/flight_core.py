"""The flight core: one control step from an IMU sample and a setpoint to motor commands.

estimator -> reference (q_d from w_d, eq 7) -> rate controller (ADRC: ESO eq 8 + law eqs 9-11, or the PID
baseline) -> allocator -> delivered torque back to the controller. Pure: no I/O, no clocks; dt comes from the
caller (the daemon measures it from HIL_SENSOR.time_usec, the offline loop from simulated time), so the same
object flies offline and over MAVLink. The slow parts (height fusion, tilt correction, thrust scale, tone tracker,
inertia estimate, ESC reports) run on blocks of samples, restarted at arming: one seed, one flight.

Per-rotor values (motor commands out, ESC rotor speeds in) are by output index at this object's edge and in the
layout's canonical order inside (autopilot/core/rotor_layout.py): for PX4's quad-X the two are the same.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

from autopilot.core.allocator import Allocation, Allocator
from autopilot.core.altitude import AltitudeController
from autopilot.core.estimator import Estimator
from autopilot.core.frames import QUAT_IDENTITY, ZERO3, Quat, Vec3
from autopilot.core.gyro_filter import GyroFilter, GyroFilterConfig
from autopilot.core.lag_estimator import RPM_FIT_CHANGE, LagEstimator, RotorLagFit
from autopilot.core.motor_model import MotorModel, MotorModelConfig
from autopilot.core.rate_control import RateController, RateInput
from autopilot.core.reference import ReferenceGenerator
from autopilot.core.thrust_scale import ThrustScale
from autopilot.core.vehicle import Vehicle


class RefKind(enum.IntEnum):
    RATE = 0  # w_d given (sticks, offboard rates, flip); q_d integrated from it
    ATTITUDE = 1  # target attitude; q_d steered to it with bounded w_d


class ThrustKind(enum.IntEnum):
    DIRECT = 0  # collective thrust_n given
    ALTITUDE = 1  # hold z_sp_m
    VELOCITY = 2  # hold vz_sp_m_s


@dataclass(slots=True)
class Setpoint:
    ref: RefKind = RefKind.ATTITUDE
    rate_rad_s: Vec3 = ZERO3
    rate_dot_rad_s2: Vec3 | None = None  # None: differenced from w_d
    q_target: Quat = QUAT_IDENTITY
    thrust: ThrustKind = ThrustKind.DIRECT
    thrust_n: float = 0.0
    z_sp_m: float = 0.0
    vz_sp_m_s: float = 0.0
    motors_on: bool = True
    airmode: bool = True  # may raise the collective to fit torque (off near the ground)
    clear_of_ground: bool = False  # flying clear of the ground: the thrust effectiveness may be learnt


@dataclass(slots=True)  # built every control step: plain slots (frozen costs ~2x per construction); immutable
class ImuInput:
    gyro_rad_s: Vec3
    accel_m_s2: Vec3
    baro_alt_m: float | None = None  # this sample's barometric altitude (m), None without one
    # Rotor speeds as the ESCs report them (ESC_STATUS rpm, by output index), None without ESC telemetry.
    rotor_speed_rad_s: tuple[float, float, float, float] | None = None
    gps_alt_m: float | None = None  # a GPS fix's altitude (m) that arrived since the last sample, else None


@dataclass(frozen=True, slots=True)
class AttitudeLoopGains:
    gain_1_s: Vec3  # MC_ROLL_P, MC_PITCH_P, MC_YAW_P
    rate_max_rad_s: Vec3


@dataclass(slots=True)  # built every control step, as ImuInput
class CoreOutput:
    motor_cmd: tuple[float, float, float, float]  # by output index
    torque_cmd_nm: Vec3
    allocation: Allocation  # its motor_cmd in canonical order
    q_est: Quat  # the estimator's attitude, z and vz (NED, m, m/s) after this sample
    z_m: float
    vz_m_s: float
    q_d: Quat
    rate_d_rad_s: Vec3
    zeta_hat_nm: Vec3
    valid: bool  # False: input was rejected and motors were held/stopped
    # The collective the mode asked for (N), before the allocator raised it for torque (airmode): what the
    # land detector reads as thrust, as PX4's reads the rate controller's throttle, not the mixer's.
    thrust_sp_n: float = 0.0


MOTORS_OFF = (0.0, 0.0, 0.0, 0.0)
# Enum members bound once: RefKind.RATE looks the member up through the enum's metaclass, ~8x a global.
_RATE, _ALTITUDE, _VELOCITY = RefKind.RATE, ThrustKind.ALTITUDE, ThrustKind.VELOCITY
DT_MIN_S = 1e-7  # steps outside [0.1 us, 1 s] are not a control loop: refused, motors off
DT_MAX_S = 1.0


@dataclass
class FlightCore:
    vehicle: Vehicle  # the controller's model of the vehicle
    controller: RateController
    altitude: AltitudeController
    estimator: Estimator
    attitude_gains: AttitudeLoopGains
    motor_config: MotorModelConfig
    gyro_filter: GyroFilterConfig = GyroFilterConfig(0.0, 0.0, 0.0, 0, 0.0, 0.0)  # none
    reference: ReferenceGenerator = field(default_factory=ReferenceGenerator)
    thrust_scale_en: bool = False  # MPC_USE_HTE: the collective asked is divided by the measured effectiveness

    def __post_init__(self) -> None:
        self.thrust_scale = ThrustScale(self.vehicle.mass_kg, self.vehicle.gravity_m_s2)
        self.gyro_filters = GyroFilter(self.gyro_filter)
        self._observer = self.controller.rate_hat_rad_s is not None
        self._lag_est: LagEstimator | None = None
        self._lag_dt_s = -1.0
        self.allocator = Allocator(self.vehicle)
        self._layout = self.vehicle.layout
        self._reorder = not self._layout.identity  # PX4's quad-X: outputs are canonical already
        self._rate_input = RateInput(QUAT_IDENTITY, ZERO3, QUAT_IDENTITY, ZERO3, ZERO3)
        self._yaw_nm = 0.0
        self.motors = MotorModel(self.motor_config, self.vehicle.rotor_thrust_max_n)
        self._rpm_fit = RotorLagFit(self.motor_config.rpm_delay_steps)
        self._report_skip = True  # the next ESC report is taken (every other one is: _rotor_report)
        self._arm_lag_estimate()

    def set_attitude_gains(self, gains: AttitudeLoopGains) -> None:
        self.attitude_gains = gains

    def set_controller(self, controller: RateController) -> None:
        """Switch rate controller mid-flight (ATT_CTRL): same estimator, q_d and rotor state; the new
        controller starts from the current rate, the altitude hold and the yaw share from rest, as a new core
        built around this one's estimator did."""
        self.controller = controller
        self._observer = controller.rate_hat_rad_s is not None
        self._arm_lag_estimate()
        controller.reset(self.estimator.last_gyro_rad_s)
        self.altitude.reset()
        self._yaw_nm = 0.0

    def set_motor_config(self, cfg: MotorModelConfig) -> None:
        """New motor model parameters, keeping the modelled rotor speeds."""
        self.motor_config = cfg
        self.motors.set_config(cfg)
        self._arm_lag_estimate()

    def _arm_lag_estimate(self) -> None:
        """Estimate the rotor lag in flight from torque and rate (autopilot/core/lag_estimator.py), starting from
        the configured lag (or a hobby rotor's, told none); ESC telemetry, once it reports, replaces it (the
        model then follows the measured rotors and fits their lag)."""
        want = self.motor_config.estimate_lag and self._observer
        self._lag_est = LagEstimator(self.vehicle.inertia_kg_m2, self.motor_config.tau_s) if want else None
        self._lag_dt_s = -1.0
        if self._lag_est is not None:
            self.motors.set_config(dataclasses.replace(self.motor_config, tau_s=self._lag_est.lag_s))

    @property
    def rate_loop_gyro_rad_s(self) -> Vec3:
        """The rate loop's last body rate: filtered, bias removed (PX4's vehicle_angular_velocity; the ULog's)."""
        return self._rate_input.rate_rad_s

    @property
    def modelled_lag_s(self) -> float:
        """The rotor lag the motor model flies with now: the configured one, or the fitted or estimated one."""
        return self.motors.cfg.tau_s

    def set_gyro_filter(self, cfg: GyroFilterConfig) -> None:
        """New gyro filters; a change restarts them settled at the last gyro sample."""
        if cfg != self.gyro_filter:
            self.gyro_filter = cfg
            self.gyro_filters = GyroFilter(cfg)
            self.gyro_filters.reset(self.estimator.last_gyro_rad_s)

    def reset_motors(self, speed_frac: tuple[float, float, float, float]) -> None:
        """Tell the motor model where the rotors are (stopped on the ground, spinning in the air), by output index."""
        self.motors.reset(self._layout.to_canonical(speed_frac) if self._reorder else speed_frac)

    def reanchor(self, reset_controller: bool = False) -> None:
        """q_d to the estimated attitude (mode entry, arming, failsafe); on arming also
        restart the observer and integrators, which mid-air would throw away zeta^."""
        self.reference.anchor(self.estimator.q)
        if reset_controller:
            g = self.estimator.last_gyro_rad_s
            self.gyro_filters.reset(g)
            self.controller.reset(g)
            self.altitude.reset()
            self.estimator.height.restart_block()
            self.thrust_scale.restart_block()
            self._report_skip = True
            self._rpm_fit.restart_block()

    def _rotor_report(self, rotors: tuple[float, float, float, float], dt_s: float) -> None:
        """ESC telemetry in, every other report (``step`` skips the others, 2.5 % of a step; the model steps on
        its fitted lag between): the notches move, the motor model follows the rotors and fits their lag."""
        if self._lag_est is not None:  # the model follows the measured rotors now: back to the configured lag
            self._lag_est = None
            self.motors.set_config(self.motor_config)
        self.gyro_filters.set_rotor_speeds(rotors)
        motors = self.motors
        frac = motors.observe_rad_s(rotors)
        # Any controller: the lead and the torque-limit clip are the motor model's, and a model that takes lagging
        # rotors for instant ones clips every command to a step's reach (the PID told of no lag tumbled, RMS 8.6).
        if frac is not None and self.motor_config.estimate_lag:
            tau = self._rpm_fit.update(frac, dt_s)
            now = motors.cfg.tau_s
            if tau is not None and abs(tau - now) > RPM_FIT_CHANGE * now:
                motors.set_config(dataclasses.replace(self.motor_config, tau_s=tau))

    def step(self, imu: ImuInput, sp: Setpoint, dt_s: float, elapsed_s: float | None = None) -> CoreOutput:
        """One control step of ``dt_s``. ``elapsed_s``, when given, is the sensor time since the last sample if
        a gap made it longer than ``dt_s`` (the glue clamps the step): the attitude estimate and the reference
        q_d advance over all of it, so both stay in vehicle time; the observer, the law and the motor model
        step ``dt_s``, the longest step their discretisations are tuned for."""
        g, a = imu.gyro_rad_s, imu.accel_m_s2
        # A sum is finite only when every term is (frames.is_finite3); unchained compares (CPython 3.11 specialises).
        if not (DT_MIN_S <= dt_s and dt_s <= DT_MAX_S) or not math.isfinite(g[0] + g[1] + g[2] + a[0] + a[1] + a[2]):
            # A bad sample never reaches the estimator or the motors.
            est = self.estimator
            return CoreOutput(MOTORS_OFF, ZERO3, Allocation(MOTORS_OFF, 0.0, ZERO3, True), est.q, est.z_m,
                              est.vz_m_s, self.reference.q_d, self.reference.rate_d_rad_s,
                              self.controller.zeta_hat_nm, False)
        est = self.estimator
        est.update(g, a, imu.baro_alt_m, dt_s, not sp.motors_on, elapsed_s, imu.gps_alt_m)
        # Learnt clear of the ground only: a spooling-up vehicle has left "landed" but the ground holds it up.
        scale = self.thrust_scale.update(a[2], dt_s, g, sp.clear_of_ground) if self.thrust_scale_en else 1.0
        ref = self.reference
        ref_dt = dt_s if elapsed_s is None else elapsed_s
        if sp.ref is _RATE:  # members, so identity: an IntEnum == is a generic compare
            ref.rate_step(sp.rate_rad_s, sp.rate_dot_rad_s2, ref_dt)
        else:
            ag = self.attitude_gains
            ref.attitude_step(sp.q_target, ag.gain_1_s, ag.rate_max_rad_s, ref_dt)
        q = est.q
        filters = self.gyro_filters
        rotors = imu.rotor_speed_rad_s
        if rotors is not None:
            if self._reorder:
                rotors = self._layout.to_canonical(rotors)
            skip = self._report_skip = not self._report_skip
            if not skip:  # 250 Hz at 500 Hz: PX4 reads DShot telemetry slower
                self._rotor_report(rotors, dt_s)
            elif self._rpm_fit.due:  # the lag fit takes two consecutive reports: this one and the next
                self._rpm_fit.stash(rotors, self.motor_config.rotor_speed_max_rad_s)
        g_f = filters.gyro(g, dt_s, est.gyro_bias_rad_s)  # the rate loop's gyro without the estimated bias
        lag_est = self._lag_est
        if lag_est is not None:
            if dt_s != self._lag_dt_s:
                lag_est.retune(dt_s, filters.lowpass)
                self._lag_dt_s = dt_s
            if lag_est.update(g_f, a[2]):
                self.motors.set_config(dataclasses.replace(self.motor_config, tau_s=lag_est.lag_s))
        # One RateInput per core, refilled: the controllers read it during update and keep no reference.
        ri = self._rate_input
        ri.q, ri.rate_rad_s, ri.q_d, ri.rate_d_rad_s, ri.rate_d_dot_rad_s2, ri.torque_measured = (
            q, g_f, ref.q_d, ref.rate_d_rad_s, ref.rate_d_dot_rad_s2, rotors is not None)
        torque = self.controller.update(ri, dt_s)
        z_m, vz_m_s = est.z_m, est.vz_m_s
        kind = sp.thrust
        if kind is _ALTITUDE:
            tilt_cos = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
            thrust = self.altitude.thrust_for_altitude(sp.z_sp_m, z_m, vz_m_s, tilt_cos, dt_s)
        elif kind is _VELOCITY:
            tilt_cos = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
            thrust = self.altitude.thrust_for_velocity(sp.vz_sp_m_s, vz_m_s, tilt_cos, dt_s)
        else:
            thrust = sp.thrust_n if math.isfinite(sp.thrust_n) else 0.0
        motors = self.motors
        lead = sp.airmode
        if sp.motors_on:
            bounds, yaw_alpha = motors.plan(dt_s, lead)
            # Yaw is not led: a rotor's spin-up reaction torque (J_r dOmega/dt) is tens of times its drag torque,
            # so a one-step lead on the yaw split turns the yaw loop into a two-sample limit cycle. The yaw share
            # is slowed so drag plus reaction deliver what the law asks (motor_model.py, yaw_share_alpha).
            self._yaw_nm += yaw_alpha * (motors.yaw_gain * torque[2] - self._yaw_nm)
            alloc = self.allocator.allocate(thrust / scale, (torque[0], torque[1], self._yaw_nm), bounds, lead)
        else:
            alloc = Allocation(MOTORS_OFF, 0.0, ZERO3, False)
        # No lead near the ground (airmode off): from stopped rotors a one-step lead would kick full throttle.
        cmd, thrusts, yaw_react_nm = motors.command(alloc.motor_cmd, dt_s, lead)
        self.thrust_scale.push_thrust(thrusts, cmd)
        if rotors is not None:
            self._rpm_fit.push_command(cmd)
        elif lag_est is not None:
            lag_est.push_motors(cmd)
        acting = self.allocator.torque_of(thrusts)
        acting = (acting[0], acting[1], acting[2] + yaw_react_nm)
        if self._observer:  # the observer sees the torque through the gyro's low-pass (gyro_filter.py)
            acting = filters.torque(acting)
            if lag_est is not None:
                # The torque of the commands as sent, lead included, as rotors that answered at once would give
                # it: the candidates' lags then stand for the rotors' own (the allocator's torque, before the
                # lead, read a 50 ms rotor as 30-40 ms).
                t = self.vehicle.rotor_thrust_max_n
                u1, u2, u3, u4 = cmd
                lag_est.push_torque(self.allocator.torque_of((t * u1 * u1, t * u2 * u2, t * u3 * u3, t * u4 * u4)))
        self.controller.push_delivered(alloc.torque_nm, acting)
        if self._reorder:
            cmd = self._layout.to_output(cmd)
        return CoreOutput(cmd, torque, alloc, q, z_m, vz_m_s, ref.q_d, ref.rate_d_rad_s,
                          self.controller.zeta_hat_nm, True, thrust if sp.motors_on else 0.0)
