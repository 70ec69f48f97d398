"""Every default and bound of the autopilot, written once.

This is the only module in the project where a default value or a bound is written:
- ``PARAM_DEFS``: the MAVLink parameters (name, default, bounds, unit, description), PX4 names where the
  meaning matches PX4's; the live values are the registry's.
- The config-file fields (``config/controller.yaml``, ``config/vehicle.yaml``) as ``FieldSpec`` tables keyed
  by field name; where a field means the same as a parameter its spec is the parameter's (``_fs``), so the
  YAML and the MAVLink parameter cannot disagree.
- The onboard flip's defaults are the double flip of the paper's sec 4.2 (``core.flip.DOUBLE_FLIP``, the
  paper's data kept with the paper's block).
- Tunables with no parameter (yet: estimator gates, altitude-hold limits, the yaw-share filter scale, the
  commander's timers): same metadata, not on the wire. The core's classes carry no defaults (``params.build``).

Order of ``PARAM_DEFS`` is the MAVLink param_index order: append new entries rather than reorder, so a
GCS's cached index stays meaningful. Rate-loop gains (MC_*RATE_*) are NOT PX4's normalised gains: they are
angular-acceleration gains, torque = J * (P*e + I*integral(e) + D*de/dt + FF*rate_sp), e = rate error in
rad/s, J the body inertia.

In the daemon the parameters win: the controller YAML supplies what has no parameter, and a field that
mirrors a parameter takes the parameter's live value. The offline loop flies the YAML as written
(``config/controller.yaml`` says where it departs from these).
"""

from __future__ import annotations

import math

from autopilot.config.schema import REQUIRED, FieldSpec
from autopilot.core.flip import DOUBLE_FLIP
from autopilot.params.types import ParamDef


def _f(name: str, default: float, lo: float, hi: float, unit: str, description: str) -> ParamDef:
    return ParamDef(name, default, lo, hi, unit, description, "float")


def _i(name: str, default: int, lo: int, hi: int, description: str) -> ParamDef:  # an enum or a switch
    return ParamDef(name, default, lo, hi, "enum", description, "int")


def _rate_pid(axis: str, short: str, what: str, p: float, i: float, lim: float) -> tuple[ParamDef, ...]:
    return (
        _f(f"MC_{axis}RATE_P", p, 0.0, 500.0, "1/s", f"{what} rate P: rad/s^2 of command per rad/s of rate error"),
        _f(f"MC_{axis}RATE_I", i, 0.0, 1000.0, "1/s^2", f"{what} rate I: rad/s^2 per rad of integrated rate error"),
        _f(f"MC_{axis}RATE_D", 0.0, 0.0, 10.0, "1", f"{what} rate D: rad/s^2 per rad/s^2 of rate error derivative"),
        _f(f"MC_{axis}RATE_FF", 0.0, 0.0, 50.0, "1/s", f"{what} rate feed-forward: rad/s^2 per rad/s of rate setpoint"),
        _f(f"MC_{short}_INT_LIM", lim, 0.0, 1000.0, "rad/s^2", f"{what} rate integrator limit (angular acceleration)"),
    )


PARAM_DEFS: tuple[ParamDef, ...] = (
    # Rate loop, PID baseline (ATT_CTRL = 1)
    *_rate_pid("ROLL", "RR", "Roll", 60.0, 100.0, 100.0),
    *_rate_pid("PITCH", "PR", "Pitch", 60.0, 100.0, 100.0),
    *_rate_pid("YAW", "YR", "Yaw", 30.0, 50.0, 50.0),
    # Rate loop, ADRC (ATT_CTRL = 0): extended state observer + bounded quaternion law
    _f("ADRC_ESO_BW", 400.0, 10.0, 2000.0, "rad/s", "ESO observer bandwidth w_o (all observer poles at exp(-w_o dt))"),
    _i("ADRC_ESO_ORDER", 3, 2, 3, "ESO order: 2 as eq 8, 3 adds zeta_dot and predicts zeta over the interval"),
    _f("ADRC_LAMBDA", 60.0, 1.0, 200.0, "1/s", "Bounded law eq 11: bandwidth lambda of the sliding variable s"),
    _f("ADRC_RHO", 25.0, 0.0, 200.0, "1/s", "Bounded law eq 11: weight rho of the attitude error in s"),
    _f("ADRC_SAT_N", 250.0, 1.0, 5000.0, "rad/s^2", "Bounded law eq 11: saturation N of the feedback acceleration"),
    _f("ADRC_MOTOR_TAU", 0.025, 0.0, 0.5, "s", "Rotor lag of the controller's motor model (ESO input and lead)"),
    _i("MOT_LEAD_EN", 1, 0, 1, "1: lead rotor commands so the modelled rotors answer faster (to motor_lead_tau_s)"),
    _f("MOT_LEAD_GMAX", 3.0, 0.0, 100.0, "norm", "Lead gain bound: a command change is led at most this many times "
       "over (a slow rotor's lead chatters in hover past ~3); 0: no bound"),
    _i("ATT_CTRL", 0, 0, 1, "Rate controller: 0 ADRC, 1 PID baseline"),
    # Attitude loop (STABILIZED, ALTCTL, level recovery)
    _f("MC_ROLL_P", 6.5, 0.0, 12.0, "1/s", "Roll attitude P: rad/s of rate setpoint per rad of roll error"),
    _f("MC_PITCH_P", 6.5, 0.0, 12.0, "1/s", "Pitch attitude P: rad/s of rate setpoint per rad of pitch error"),
    _f("MC_YAW_P", 2.8, 0.0, 5.0, "1/s", "Yaw attitude P: rad/s of rate setpoint per rad of yaw error"),
    # Manual sticks (ACRO, STABILIZED)
    _f("MC_ACRO_R_MAX", 720.0, 0.0, 1800.0, "deg/s", "ACRO max roll rate at full stick"),
    _f("MC_ACRO_P_MAX", 720.0, 0.0, 1800.0, "deg/s", "ACRO max pitch rate at full stick"),
    _f("MC_ACRO_Y_MAX", 540.0, 0.0, 1800.0, "deg/s", "ACRO max yaw rate at full stick"),
    _f("MC_ACRO_EXPO", 0.69, 0.0, 1.0, "norm", "ACRO roll/pitch stick expo: 0 linear, 1 cubic"),
    _f("MC_ACRO_EXPO_Y", 0.69, 0.0, 1.0, "norm", "ACRO yaw stick expo: 0 linear, 1 cubic"),
    _f("MPC_MAN_TILT_MAX", 35.0, 0.0, 90.0, "deg", "STABILIZED/ALTCTL max tilt at full stick"),
    # Thrust and altitude hold (ALTCTL, takeoff, landing, failsafe descent)
    _f("MPC_THR_HOVER", 0.33, 0.05, 0.9, "norm", "Collective thrust that hovers the vehicle"),
    _f("MPC_Z_P", 1.0, 0.0, 1.5, "1/s", "Altitude P: m/s of climb setpoint per m of altitude error"),
    _f("MPC_Z_VEL_P_ACC", 4.0, 0.0, 15.0, "1/s", "Vertical velocity P: m/s^2 per m/s of climb-rate error"),
    _f("MPC_Z_VEL_I_ACC", 2.0, 0.0, 3.0, "1/s^2", "Vertical velocity I: m/s^2 per m of integrated climb-rate error"),
    _f("MPC_Z_VEL_MAX_UP", 3.0, 0.5, 8.0, "m/s", "Max climb rate"),
    _f("MPC_Z_VEL_MAX_DN", 1.5, 0.5, 4.0, "m/s", "Max descent rate"),
    _f("MPC_TKO_SPEED", 1.5, 0.5, 5.0, "m/s", "Takeoff climb rate"),
    _f("MIS_TAKEOFF_ALT", 2.5, 0.5, 100.0, "m", "Takeoff altitude above home when the command gives none"),
    _f("MPC_LAND_SPEED", 0.7, 0.2, 3.0, "m/s", "Landing descent rate (also failsafe land)"),
    # Failsafes
    _f("COM_OF_LOSS_T", 0.5, 0.0, 60.0, "s", "Offboard setpoint stream loss timeout before COM_OBL_ACT"),
    _i("COM_OBL_ACT", 1, 0, 1, "Offboard loss action: 0 land, 1 hold level altitude then land after COM_OBL_HOLD_T"),
    _f("COM_OBL_HOLD_T", 5.0, 0.0, 300.0, "s", "Offboard loss: hold duration before landing (COM_OBL_ACT 1)"),
    _f("COM_DL_LOSS_T", 10.0, 1.0, 300.0, "s", "GCS link (heartbeat) loss timeout before NAV_DLL_ACT"),
    _i("NAV_DLL_ACT", 0, 0, 3, "GCS link loss action (PX4 values): 0 off, 1 hold, 2 return (=land here), 3 land"),
    _f("COM_ARM_IMU_T", 0.5, 0.005, 5.0, "s", "Max IMU sample age allowed to arm"),
    _f("COM_IMU_LOSS_T", 0.05, 0.005, 1.0, "s", "IMU stale timeout: older samples trigger the IMU-loss failsafe"),
    # Onboard flip manoeuvre
    _f("FLIP_W_MAX", DOUBLE_FLIP.rate_max_rad_s, 1.0, 50.0, "rad/s", "Flip peak body rate (paper's value 26 rad/s)"),
    _f("FLIP_RAMP_T", DOUBLE_FLIP.ramp_up_s, 0.01, 2.0, "s", "Flip rate ramp-up and ramp-down time"),
    _f("FLIP_ELEV_T", DOUBLE_FLIP.elevation_s, 0.0, 5.0, "s", "Flip climb phase duration before rotating"),
    _f("FLIP_MIN_ALT", 2.0, 0.0, 100.0, "m", "Minimum altitude above home to start a flip"),
    _f("FLIP_MAX_TILT", 10.0, 0.0, 45.0, "deg", "Maximum tilt to start a flip (must be near level)"),
    _f("FLIP_THR_FRAC", 0.4, 0.0, 1.0, "norm", "Collective during rotation, x the weight (docs/method.md: not 0.2)"),
    _f("FLIP_THR_ELEV", DOUBLE_FLIP.thrust_elevation, 1.0, 3.0, "norm", "Collective during the climb, x the weight"),
    _f("COM_SPOOLUP_TIME", 1.0, 0.0, 5.0, "s", "Rotors idle this long after arming before a takeoff climbs"),
    _f("COM_DISARM_LAND", 2.0, -1.0, 20.0, "s", "Disarm this long after landing, in any mode, once the vehicle has "
       "flown since arming (PX4's); 0 or less: only AUTO.LAND disarms"),
    _f("COM_ARM_TILT", 30.0, 1.0, 90.0, "deg", "Maximum tilt to arm"),
    _f("COM_SIM_LOSS_T", 2.5, 0.1, 60.0, "s", "Wall time without any IMU sample before the sim link counts as lost"),
    # Gyro filters of the rate loop (autopilot/core/gyro_filter.py), PX4's names
    _i("ADRC_LAG_EST", 1, 0, 1, "1: estimate the rotor lag in flight (from ESC rpm, else from torque and rate)"),
    _f("FLIP_FF_PREVIEW", 0.015, 0.0, 0.1, "s", "Flip: acceleration feed-forward taken this far ahead (torque slew)"),
    _f("IMU_GYRO_CUTOFF", 25.0, 0.0, 1000.0, "Hz", "Gyro low-pass cutoff (2nd-order Butterworth); 0 disables"),
    _f("IMU_GYRO_NF0_FRQ", 0.0, 0.0, 1000.0, "Hz", "Gyro static notch centre; 0 disables"),
    _f("IMU_GYRO_NF0_BW", 20.0, 0.0, 200.0, "Hz", "Gyro static notch bandwidth"),
    _i("IMU_GYRO_DNF_EN", 0, 0, 1, "Gyro notches following each rotor's ESC-reported RPM: 1 on, 0 off"),
    _i("IMU_GYRO_DNF_HMC", 1, 1, 4, "Rotor-speed notch harmonics per rotor (2: rotor and 2-blade pass)"),
    _f("IMU_GYRO_DNF_BW", 15.0, 1.0, 100.0, "Hz", "Rotor-speed notch bandwidth"),
    _f("IMU_GYRO_DNF_MIN", 100.0, 0.0, 200.0, "Hz", "Rotor-speed notches off below this frequency"),
    # Logging (autopilot/daemon/ulog_recorder.py), PX4's name and its first two meanings
    _i("SDLOG_MODE", 0, -1, 0, "ULog: -1 off, 0 a file per arming until disarm (set in flight: ends / starts a file)"),
    # Periodic disturbance (core/tone.py), thrust effectiveness (core/thrust_scale.py), inertia (inertia_estimate)
    _i("ADRC_TONE_EN", 1, 0, 1, "1: a periodic disturbance found in zeta^ becomes the ESO's internal model"),
    _f("ADRC_TONE_FMIN", 2.0, 0.5, 100.0, "Hz", "Tone tracker: lowest disturbance frequency modelled"),
    _f("ADRC_TONE_FMAX", 12.0, 1.0, 200.0, "Hz", "Tone tracker: highest disturbance frequency modelled"),
    _f("ADRC_TONE_AMIN", 2.0, 0.0, 1000.0, "rad/s^2", "Tone tracker: band-passed RMS of zeta^/J to lock a tone"),
    _i("MPC_USE_HTE", 1, 0, 1, "1: scale the collective by the thrust effectiveness measured in flight"),
    _i("ADRC_J_EST", 1, 0, 1, "1: learn roll and pitch inertia in flight from zeta^ (with ESC telemetry)"),
    _f("ADRC_TONE_LAG", 0.015, 0.0, 0.2, "s", "Tone tracker: a locked tone is cancelled this far ahead (rotor lag)"),
)

_BY_NAME = {d.name: d for d in PARAM_DEFS}


def _fs(name: str) -> FieldSpec:
    """The config field that means the same as parameter ``name``: its default, bounds, unit, description."""
    d = _BY_NAME[name]
    return FieldSpec(d.default, d.lo, d.hi, d.unit, d.description)


def _fs3(roll: str, pitch: str, yaw: str) -> FieldSpec:
    """A per-axis (roll, pitch, yaw) config field from three parameters; bounds per element."""
    ds = [_BY_NAME[n] for n in (roll, pitch, yaw)]
    return FieldSpec(tuple(float(d.default) for d in ds), tuple(d.lo for d in ds), tuple(d.hi for d in ds),
                     ds[0].unit, f"{ds[0].description} (and {pitch}, {yaw})")


# -- config/controller.yaml ----------------------------------------------------------------------------------
ADRC_FIELDS: dict[str, FieldSpec] = {
    "lambda_1_s": _fs("ADRC_LAMBDA"),
    "rho_1_s": _fs("ADRC_RHO"),
    "sat_n_rad_s2": _fs("ADRC_SAT_N"),
    "eso_bandwidth_rad_s": _fs("ADRC_ESO_BW"),
    "eso_order": _fs("ADRC_ESO_ORDER"),
    "eso_predict_samples": FieldSpec(0.5, 0.0, 5.0, "samples", "ESO order 3: zeta predicted this far ahead"),
    "motor_tau_s": _fs("ADRC_MOTOR_TAU"),
    "motor_delay_steps": FieldSpec(0, 0, 10, "samples", "modelled command delay"),
    "motor_lead_tau_s": FieldSpec(0.014, 0.0, 1.0, "s", "rotor lag after lead compensation (MOT_LEAD_EN); null: none"),
    "motor_lead_gain_max": _fs("MOT_LEAD_GMAX"),
    "estimate_lag": FieldSpec(True, doc="estimate the rotor lag in flight (ADRC_LAG_EST)"),
    "tone_enabled": FieldSpec(True, doc="model a periodic disturbance found in zeta^ (ADRC_TONE_EN)"),
    "tone_f_min_hz": _fs("ADRC_TONE_FMIN"),
    "tone_f_max_hz": _fs("ADRC_TONE_FMAX"),
    "tone_amp_min_rad_s2": _fs("ADRC_TONE_AMIN"),
    "inertia_est": FieldSpec(True, doc="learn roll and pitch inertia in flight (ADRC_J_EST)"),
    "tone_lag_s": _fs("ADRC_TONE_LAG"),
}
GYRO_FILTER_FIELDS: dict[str, FieldSpec] = {
    "cutoff_hz": _fs("IMU_GYRO_CUTOFF"),
    "notch_hz": _fs("IMU_GYRO_NF0_FRQ"),
    "notch_bw_hz": _fs("IMU_GYRO_NF0_BW"),
    # Off by default, as PX4 ships IMU_GYRO_DNF_EN: behind the 25 Hz low-pass they change no RMS of the paper flip
    # (at the profile's vibration and at twice it) and add about 8 % to a control step.
    "rpm_harmonics": FieldSpec(0, 0, 4, "harmonics", "rotor-speed notches per rotor (DNF_HMC if DNF_EN; 0: off)"),
    "rpm_bw_hz": _fs("IMU_GYRO_DNF_BW"),
    "rpm_min_hz": _fs("IMU_GYRO_DNF_MIN"),
}
# The PID's own gyro filter: none, its best (paper flip RMS 0.24 rad/s; 0.43 at 80 Hz, 0.69 at 40 Hz; D = 0).
PID_GYRO_FILTER_FIELDS: dict[str, FieldSpec] = {
    **GYRO_FILTER_FIELDS,
    "cutoff_hz": FieldSpec(0.0, 0.0, 1000.0, "Hz", "the PID baseline's gyro low-pass cutoff; 0 = none"),
    "rpm_harmonics": FieldSpec(0, 0, 4, "harmonics", "the PID baseline's rotor-speed notches per rotor; 0 = none"),
}
PID_FIELDS: dict[str, FieldSpec] = {
    "p_1_s": _fs3("MC_ROLLRATE_P", "MC_PITCHRATE_P", "MC_YAWRATE_P"),
    "i_1_s2": _fs3("MC_ROLLRATE_I", "MC_PITCHRATE_I", "MC_YAWRATE_I"),
    "d": _fs3("MC_ROLLRATE_D", "MC_PITCHRATE_D", "MC_YAWRATE_D"),
    "ff_1_s": _fs3("MC_ROLLRATE_FF", "MC_PITCHRATE_FF", "MC_YAWRATE_FF"),
    "int_lim_rad_s2": _fs3("MC_RR_INT_LIM", "MC_PR_INT_LIM", "MC_YR_INT_LIM"),
}
ALTITUDE_FIELDS: dict[str, FieldSpec] = {
    "pos_p_1_s": _fs("MPC_Z_P"),
    "vel_p_1_s": _fs("MPC_Z_VEL_P_ACC"),
    "vel_i_1_s2": _fs("MPC_Z_VEL_I_ACC"),
    "vel_max_up_m_s": _fs("MPC_Z_VEL_MAX_UP"),
    "vel_max_down_m_s": _fs("MPC_Z_VEL_MAX_DN"),
    "accel_max_m_s2": FieldSpec(10.0, 0.5, 50.0, "m/s^2", "bound on the vertical acceleration command"),
    "thrust_min_mg": FieldSpec(0.1, 0.0, 1.0, "m g", "least collective the altitude hold commands"),
    "thrust_max_mg": FieldSpec(2.5, 1.0, 10.0, "m g", "most collective the altitude hold commands"),
}
CONTROLLER_RATE_HZ = FieldSpec(500.0, 50.0, 4000.0, "Hz", "control rate = IMU rate")
FLIP_FF_PREVIEW = _fs("FLIP_FF_PREVIEW")
HOVER_THRUST_EST = FieldSpec(True, doc="scale the collective by the measured thrust effectiveness (MPC_USE_HTE)")
ATTITUDE_P = _fs3("MC_ROLL_P", "MC_PITCH_P", "MC_YAW_P")
ATTITUDE_RATE_MAX = FieldSpec((3.5, 3.5, 2.0), 0.1, 50.0, "rad/s", "attitude loop: largest rate setpoint per axis")

# -- the controller's model: no parameter, no YAML key -----------------------------------------------------
ESTIMATOR_FIELDS: dict[str, FieldSpec] = {
    "accel_gain_1_s": FieldSpec(0.2, 0.0, 10.0, "1/s", "tilt correction bandwidth when trusted (PX4 ATT_W_ACC)"),
    "accel_fade_in_s": FieldSpec(1.0, 0.0, 10.0, "s", "correction ramps up over this long once trusted again"),
    "accel_trust_band_g": FieldSpec(0.1, 0.0, 1.0, "g", "accel trusted while | |a|/g - 1 | is below this"),
    "rate_gate_rad_s": FieldSpec(1.0, 0.0, 50.0, "rad/s", "accel ignored above this |w|"),
    "accel_cutoff_hz": FieldSpec(10.0, 0.0, 1000.0, "Hz", "tilt correction's accel Butterworth (IMU_ACCEL_CUTOFF)"),
    "align_window_s": FieldSpec(0.2, 0.0, 10.0, "s", "initial tilt: mean accel over this long at rest"),
    "rest_gain_1_s": FieldSpec(10.0, 0.0, 100.0, "1/s", "tilt correction bandwidth, motors off (no fade-in)"),
    # At rest a 4 s time constant on a gyro that reads the bias alone. In flight none: in a steady hover the correction
    # sees the estimate's own tilt, not the bias (estimator.py); 0.05-0.4 1/s^2 left a hover 2.2-2.6 deg off, seed 1.
    "bias_gain_1_s2": FieldSpec(0.0, 0.0, 10.0, "1/s^2", "gyro bias: the tilt correction's integral gain in "
                                "flight (Mahony k_i)"),
    "rest_bias_gain_1_s2": FieldSpec(2.5, 0.0, 100.0, "1/s^2", "gyro bias: the integral gain with the motors off"),
    "gyro_bias_max_rad_s": FieldSpec(0.1, 0.0, 1.0, "rad/s", "bound on the gyro bias estimate (5.7 deg/s)"),
    "align_tol_rad": FieldSpec(math.radians(1.0), 0.0, 1.0, "rad", "aligned: filtered accel within this of "
                               "the estimate's up ..."),
    "align_hold_s": FieldSpec(0.1, 0.0, 10.0, "s", "... for this long, motors off"),
    "baro_pos_gain_1_s": FieldSpec(4.0, 0.0, 100.0, "1/s", "vertical complementary filter: position gain"),
    "baro_vel_gain_1_s2": FieldSpec(4.0, 0.0, 100.0, "1/s^2", "vertical complementary filter: velocity gain"),
    "gravity_m_s2": FieldSpec(9.81, 0.0, 30.0, "m/s^2", "gravity; the vehicle's"),
}
MOTOR_YAW_FILTER_SCALE = FieldSpec(2.0, 0.0, 10.0, "-", "the yaw share's time constant is this x T_r (motor_model)")

# -- the commander: no parameter -----------------------------------------------------------------------------
STICKS_LOSS_S = FieldSpec(0.5, 0.0, 60.0, "s", "manual control lost after this long without sticks")
YAW_RATE_MAX_RAD_S = FieldSpec(math.radians(150.0), 0.0, 20.0, "rad/s", "yaw rate at full stick in STABILIZED/ALTCTL")
IDLE_THRUST_MG = FieldSpec(0.05, 0.0, 1.0, "m g", "collective of idling rotors, armed on the ground")
DT_MIN_SAMPLES = FieldSpec(0.1, 0.0, 1.0, "samples", "shortest control step accepted, in nominal samples")
DT_MAX_SAMPLES = FieldSpec(10.0, 1.0, 100.0, "samples", "longest control step integrated, in nominal samples")

# -- config/vehicle.yaml (paper sec 4 and stated choices; sources in the file) ----------------------------
NOISE_FIELDS: dict[str, FieldSpec] = {
    "gyro_noise_rad_s": FieldSpec(0.0, 0.0, 1.0, "rad/s", "gyro white noise std per sample"),
    "gyro_bias_walk_rad_s2": FieldSpec(0.0, 0.0, 1.0, "rad/s/sqrt(s)", "gyro bias random walk"),
    "accel_noise_m_s2": FieldSpec(0.0, 0.0, 10.0, "m/s^2", "accelerometer white noise std"),
    "accel_bias_walk_m_s3": FieldSpec(0.0, 0.0, 10.0, "m/s^2/sqrt(s)", "accel bias random walk"),
    "baro_noise_m": FieldSpec(0.0, 0.0, 10.0, "m", "barometric altitude noise std"),
}
# The plant's imperfections. Every default is the idealised vehicle (an effect off), so a vehicle file
# names the effects it has; config/vehicle.yaml (realistic) gives its sources.
MOTOR_FIELDS: dict[str, FieldSpec] = {
    "kv_rpm_v": FieldSpec(0.0, 0.0, 10000.0, "rpm/V", "motor velocity constant; 0: idealised rotor (lag only)"),
    "current_max_a": FieldSpec(0.0, 0.0, 200.0, "A", "current limit: spin-up torque at most Kt I_max"),
    "no_load_current_a": FieldSpec(0.0, 0.0, 10.0, "A", "current that produces no torque"),
    "esc_brake": FieldSpec(False, doc="the ESC brakes on spin-down (else the rotor coasts on its drag)"),
}
BATTERY_FIELDS: dict[str, FieldSpec] = {
    "cells": FieldSpec(0, 0, 14, "cells", "in series; 0: an ideal supply (no sag)"),
    "capacity_ah": FieldSpec(0.0, 0.0, 100.0, "Ah", "pack capacity"),
    "internal_resistance_ohm": FieldSpec(0.0, 0.0, 1.0, "ohm", "pack resistance: sag = I R"),
    "charge_start": FieldSpec(1.0, 0.0, 1.0, "-", "state of charge at the start"),
}
IMU_FIELDS: dict[str, FieldSpec] = {
    "vibration_accel_m_s2": FieldSpec(0.0, 0.0, 200.0, "m/s^2", "rotor-synchronous accel vibration at hover, a rotor"),
    "vibration_gyro_rad_s": FieldSpec(0.0, 0.0, 10.0, "rad/s", "rotor-synchronous gyro vibration at hover, per rotor"),
    "imbalance_spread": FieldSpec(0.0, 0.0, 1.0, "-", "each rotor's imbalance within 1 +- this (seeded)"),
    "blades": FieldSpec(2, 1, 6, "blades", "blade-pass tone at blades x the rotor frequency"),
    "blade_pass_ratio": FieldSpec(0.0, 0.0, 10.0, "-", "blade-pass tone amplitude against the rotor tone"),
    "lpf_hz": FieldSpec(0.0, 0.0, 10000.0, "Hz", "the chip's low-pass cutoff; 0: none"),
    "internal_rate_hz": FieldSpec(0.0, 0.0, 64000.0, "Hz", "internal sample rate, decimated; 0: the output rate"),
    "gyro_range_rad_s": FieldSpec(0.0, 0.0, 100.0, "rad/s", "gyro full scale (clips); 0: none"),
    "accel_range_m_s2": FieldSpec(0.0, 0.0, 1000.0, "m/s^2", "accelerometer full scale (clips); 0: none"),
}
ESC_TELEMETRY_FIELDS: dict[str, FieldSpec] = {
    "enabled": FieldSpec(False, doc="the SITL sends rotor RPM (ESC_STATUS) with each sample"),
    "rpm_noise": FieldSpec(0.0, 0.0, 10000.0, "rpm", "standard deviation of a report"),
    "delay_s": FieldSpec(0.0, 0.0, 1.0, "s", "age of a report when it is sent"),
    "motor_poles": FieldSpec(0, 0, 64, "poles", "quantise as DShot's eRPM period (even; 14 typical); 0: exact"),
}
ROTOR_FIELDS: dict[str, FieldSpec] = {
    "position_m": FieldSpec(REQUIRED, -5.0, 5.0, "m", "body FRD position from the CoM (CA_ROTORn_PX/PY/PZ)"),
    "direction": FieldSpec(REQUIRED, doc="spin seen from above (CA_ROTORn_KM > 0: ccw)", choices=("ccw", "cw")),
}
VEHICLE_FIELDS: dict[str, FieldSpec] = {
    "mass_kg": FieldSpec(1.033, 0.05, 50.0, "kg", "total mass (paper sec 4)"),
    "inertia_kg_m2": FieldSpec((0.00653, 0.00653, 0.010), 1e-6, 10.0, "kg m^2", "diagonal inertia Jxx, Jyy, Jzz"),
    "gravity_m_s2": FieldSpec(9.81, 0.0, 30.0, "m/s^2", "gravity (paper sec 4)"),
    "arm_length_m": FieldSpec(0.225, 0.02, 2.0, "m", "centre to rotor distance of the quad-X without a rotors list"),
    "thrust_coef_n_s2": FieldSpec(8.0e-6, 1e-9, 1e-2, "N/(rad/s)^2", "rotor thrust = k_f * Omega^2"),
    "torque_coef_m": FieldSpec(0.016, 0.0, 0.2, "m", "rotor drag torque / thrust ratio"),
    "rotor_speed_max_rad_s": FieldSpec(1000.0, 10.0, 1e5, "rad/s", "rotor speed at command 1"),
    "rotor_inertia_kg_m2": FieldSpec(2.0e-5, 0.0, 1e-2, "kg m^2", "one rotor+motor inertia J_r"),
    "motor_time_constant_s": FieldSpec(0.025, 0.0, 1.0, "s", "first-order rotor speed lag"),
    "drag_coef_n_s2_m2": FieldSpec(0.0, 0.0, 10.0, "N/(m/s)^2", "quadratic body drag"),
    "ground_effect": FieldSpec(False, doc="thrust gain near the ground (Cheeseman-Bennett)"),
    "rotor_radius_m": FieldSpec(0.127, 0.005, 1.0, "m", "for ground effect"),
    "noise": FieldSpec(doc="sensor noise", fields=NOISE_FIELDS),
    "motor": FieldSpec(doc="motor and ESC", fields=MOTOR_FIELDS),
    "battery": FieldSpec(doc="the pack", fields=BATTERY_FIELDS),
    "imu": FieldSpec(doc="the IMU chip: vibration, filter, sampling, range", fields=IMU_FIELDS),
    "esc_telemetry": FieldSpec(doc="rotor RPM reports (bidirectional DShot)", fields=ESC_TELEMETRY_FIELDS),
    "rotors": FieldSpec((), doc="per output index: position and spin; none: PX4's quad-X of arm_length_m",
                        fields=ROTOR_FIELDS),
}
