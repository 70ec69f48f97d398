"""The topics of the daemon's ULog: PX4's names, fields and units (a subset of each uORB message), and our own two.

PX4's (msg/*.msg of PX4 v1.15; body FRD, NED, SI units, timestamps in us of sensor time, as PX4 in lockstep SITL):

    vehicle_angular_velocity   xyz: the rate loop's gyro, filtered and bias-free (rad/s)
    vehicle_rates_setpoint     roll, pitch, yaw: w_d (rad/s); thrust_body: [0, 0, -collective / max]
    vehicle_attitude           q: the estimate, body -> NED, w x y z
    vehicle_attitude_setpoint  q_d; thrust_body as above
    actuator_motors            control[12]: the motor commands sent [0, 1], NaN for outputs that do not exist
    sensor_combined            gyro_rad, accelerometer_m_s2: the raw IMU sample (specific force)
    vehicle_local_position     z, vz: the estimate (NED, m, m/s); x, y, vx, vy not estimated (invalid, 0)
    vehicle_status             arming_state (1 disarmed, 2 armed), nav_state (PX4's NAVIGATION_STATE_*)
    vehicle_land_detected      landed, maybe_landed, ground_contact
    battery_status             the plant's pack as the SITL reports it (only when the plant models one)

Our own:

    adrc_status   zeta_hat (N m): the ESO's disturbance estimate; omega_hat (rad/s): its rate estimate; s (rad/s):
                  eq 11's sliding variable w~ + rho sign(q~0) q~v, on the rate the law used; torque_cmd,
                  torque_delivered (N m): the law's command and what the allocator fitted; saturated: the
                  allocator cut something. NaN where the controller (the PID) has no observer or no s.
    flip_status   phase (eq 14's: 0 elevation, 1 increase, 2 top, 3 decrease, 4 hover, 5 done; -1 no flip);
                  rotation_rad[3]: the body rates integrated since the flip began (rad)

The topics logged every control step are packed together in one ``struct.pack`` (``StepPacker``): ~2 us a
step, after the actuator reply is on the wire.
"""

from __future__ import annotations

import math
import struct

from autopilot.core.frames import Quat, Vec3, q_error, q_rotate_inv, sub
from autopilot.daemon.ulog_file import Topic
from autopilot.identity.px4_modes import FlightMode

NAN = math.nan
ARMING_STATE_DISARMED, ARMING_STATE_ARMED = 1, 2
VEHICLE_TYPE_ROTARY_WING = 1
# PX4's vehicle_status NAVIGATION_STATE_* of the modes we fly.
NAV_STATE = {FlightMode.ALTCTL: 1, FlightMode.LOITER: 4, FlightMode.ACRO: 10, FlightMode.OFFBOARD: 14,
             FlightMode.STABILIZED: 15, FlightMode.TAKEOFF: 17, FlightMode.LAND: 18}
F3 = "float[3]"

VEHICLE_ANGULAR_VELOCITY = Topic("vehicle_angular_velocity", (("uint64_t", "timestamp_sample"), (F3, "xyz")), 0)
VEHICLE_RATES_SETPOINT = Topic("vehicle_rates_setpoint", (("float", "roll"), ("float", "pitch"), ("float", "yaw"),
                                                          (F3, "thrust_body"), ("bool", "reset_integral")), 1)
VEHICLE_ATTITUDE = Topic("vehicle_attitude", (("uint64_t", "timestamp_sample"), ("float[4]", "q"),
                                              ("float[4]", "delta_q_reset"), ("uint8_t", "quat_reset_counter")), 2)
VEHICLE_ATTITUDE_SETPOINT = Topic("vehicle_attitude_setpoint", (("float[4]", "q_d"), (F3, "thrust_body")), 3)
ACTUATOR_MOTORS = Topic("actuator_motors", (("uint64_t", "timestamp_sample"), ("uint16_t", "reversible_flags"),
                                            ("float[12]", "control")), 4)
SENSOR_COMBINED = Topic("sensor_combined", ((F3, "gyro_rad"), ("uint32_t", "gyro_integral_dt"),
                                            ("int32_t", "accelerometer_timestamp_relative"),
                                            (F3, "accelerometer_m_s2"), ("uint32_t", "accelerometer_integral_dt")), 5)
VEHICLE_LOCAL_POSITION = Topic("vehicle_local_position", (
    ("uint64_t", "timestamp_sample"), ("bool", "xy_valid"), ("bool", "z_valid"), ("bool", "v_xy_valid"),
    ("bool", "v_z_valid"), ("float", "x"), ("float", "y"), ("float", "z"), ("float", "vx"), ("float", "vy"),
    ("float", "vz")), 6)
ADRC_STATUS = Topic("adrc_status", ((F3, "zeta_hat"), (F3, "omega_hat"), (F3, "s"), (F3, "torque_cmd"),
                                    (F3, "torque_delivered"), ("bool", "saturated")), 7)
FLIP_STATUS = Topic("flip_status", (("int8_t", "phase"), (F3, "rotation_rad")), 8)
VEHICLE_STATUS = Topic("vehicle_status", (("uint64_t", "armed_time"), ("uint8_t", "arming_state"),
                                          ("uint8_t", "nav_state"), ("bool", "failsafe"),
                                          ("uint8_t", "vehicle_type")), 9)
VEHICLE_LAND_DETECTED = Topic("vehicle_land_detected", (("bool", "ground_contact"), ("bool", "maybe_landed"),
                                                        ("bool", "landed")), 10)
BATTERY_STATUS = Topic("battery_status", (("bool", "connected"), ("float", "voltage_v"), ("float", "current_a"),
                                          ("float", "discharged_mah"), ("float", "remaining"),
                                          ("uint8_t", "cell_count")), 11)

STEP_TOPICS = (VEHICLE_ANGULAR_VELOCITY, VEHICLE_RATES_SETPOINT, VEHICLE_ATTITUDE, VEHICLE_ATTITUDE_SETPOINT,
               ACTUATOR_MOTORS, SENSOR_COMBINED, VEHICLE_LOCAL_POSITION, ADRC_STATUS)
ALL_TOPICS = (*STEP_TOPICS, FLIP_STATUS, VEHICLE_STATUS, VEHICLE_LAND_DETECTED, BATTERY_STATUS)
_UNUSED_MOTORS = (NAN,) * 8
_NO_RESET = (1.0, 0.0, 0.0, 0.0)
NAN3 = (NAN, NAN, NAN)


def sliding_variable(q: Quat, rate_rad_s: Vec3, q_d: Quat, rate_d_rad_s: Vec3, rho_1_s: float) -> Vec3:
    """Eq 11's s = w~ + rho sign(q~0) q~v, with w~ = w - R(q~)^T w_d, composed from the frame helpers as
    tests/test_core_bounds.py composes the law (the core's written-out copy, autopilot/core/adrc.py, is
    the hot path's; this runs off the control step)."""
    qe = q_error(q_d, q)
    w_err = sub(rate_rad_s, q_rotate_inv(qe, rate_d_rad_s))
    rho = rho_1_s if qe[0] >= 0.0 else -rho_1_s
    return (w_err[0] + rho * qe[1], w_err[1] + rho * qe[2], w_err[2] + rho * qe[3])


class StepPacker:
    """The topics of one control step as one byte string: their D messages back to back."""

    def __init__(self) -> None:
        self._struct = struct.Struct("<" + "".join(t.codes for t in STEP_TOPICS))
        self._heads = [t.head() for t in STEP_TOPICS]

    def pack(self, t_us: int, dt_us: int, gyro_loop: Vec3, rate_d: Vec3, thrust_norm: float, q: Quat, q_d: Quat,
             motors: tuple[float, float, float, float], gyro_raw: Vec3, accel: Vec3, z_m: float, vz_m_s: float,
             zeta_hat: Vec3, omega_hat: Vec3, s: Vec3, torque_cmd: Vec3, torque_delivered: Vec3,
             saturated: bool) -> bytes:
        h = self._heads
        thrust_body = (0.0, 0.0, -thrust_norm)
        return self._struct.pack(
            *h[0], t_us, t_us, *gyro_loop,
            *h[1], t_us, *rate_d, *thrust_body, False,
            *h[2], t_us, t_us, *q, *_NO_RESET, 0,
            *h[3], t_us, *q_d, *thrust_body,
            *h[4], t_us, t_us, 0, *motors, *_UNUSED_MOTORS,
            *h[5], t_us, *gyro_raw, dt_us, 0, *accel, dt_us,
            *h[6], t_us, t_us, False, True, False, True, 0.0, 0.0, z_m, 0.0, 0.0, vz_m_s,
            *h[7], t_us, *zeta_hat, *omega_hat, *s, *torque_cmd, *torque_delivered, saturated)
