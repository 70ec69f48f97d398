"""The live parameters pushed into the core and the commander, as PX4's ``parameters_updated()`` does.

``controller_config`` and ``commander_config`` build the typed configs from the registry (a field that
mirrors a parameter takes its live value; the rest comes from the controller YAML and ``defs``).
``apply_param_changes`` runs at a control-step boundary when the registry moved: it retunes the core
through its setters, keeping observer and integrator state, or swaps the rate controller when ATT_CTRL
changed it, and gives the commander its new config. Nothing else writes into the core's objects.
"""

from __future__ import annotations

import dataclasses
import logging
import math

from autopilot.commander.commander import Commander
from autopilot.commander.config import CommanderConfig
from autopilot.commander.modes import ModeLimits
from autopilot.core.flight_core import FlightCore
from autopilot.core.gyro_filter import GyroFilterConfig
from autopilot.core.pid import PidGains, PidRateController
from autopilot.core.rate_control import AdrcRateController
from autopilot.core.vehicle import Vehicle
from autopilot.params import build, defs
from autopilot.params.controller import ControllerConfig
from autopilot.params.registry import ParamRegistry

log = logging.getLogger(__name__)
_AXES = ("ROLL", "PITCH", "YAW")
_INT_LIMS = ("RR", "PR", "YR")


def controller_kind(reg: ParamRegistry) -> str:
    return "pid" if int(reg.get("ATT_CTRL")) == 1 else "adrc"


def controller_config(reg: ParamRegistry, base: ControllerConfig) -> ControllerConfig:
    """``base`` (the controller YAML) with every field that mirrors a parameter at its live value."""
    g = reg.get
    adrc = dataclasses.replace(
        base.adrc, lambda_1_s=float(g("ADRC_LAMBDA")), rho_1_s=float(g("ADRC_RHO")),
        sat_n_rad_s2=float(g("ADRC_SAT_N")), eso_bandwidth_rad_s=float(g("ADRC_ESO_BW")),
        eso_order=int(g("ADRC_ESO_ORDER")), motor_tau_s=float(g("ADRC_MOTOR_TAU")),
        motor_lead_tau_s=(base.adrc.motor_lead_tau_s if base.adrc.motor_lead_tau_s is not None else 0.0)
        if int(g("MOT_LEAD_EN")) else None, motor_lead_gain_max=float(g("MOT_LEAD_GMAX")),
        estimate_lag=bool(int(g("ADRC_LAG_EST"))), tone_enabled=bool(int(g("ADRC_TONE_EN"))),
        tone_f_min_hz=float(g("ADRC_TONE_FMIN")), tone_f_max_hz=float(g("ADRC_TONE_FMAX")),
        tone_amp_min_rad_s2=float(g("ADRC_TONE_AMIN")), inertia_est=bool(int(g("ADRC_J_EST"))),
        tone_lag_s=float(g("ADRC_TONE_LAG")))

    def axes(fmt: str, names: tuple[str, ...] = _AXES) -> tuple[float, float, float]:
        a, b, c = (float(g(fmt.format(n))) for n in names)
        return (a, b, c)

    pid = PidGains(axes("MC_{}RATE_P"), axes("MC_{}RATE_I"), axes("MC_{}RATE_D"), axes("MC_{}RATE_FF"),
                   axes("MC_{}_INT_LIM", _INT_LIMS))
    altitude = dataclasses.replace(
        base.altitude, pos_p_1_s=float(g("MPC_Z_P")), vel_p_1_s=float(g("MPC_Z_VEL_P_ACC")),
        vel_i_1_s2=float(g("MPC_Z_VEL_I_ACC")), vel_max_up_m_s=float(g("MPC_Z_VEL_MAX_UP")),
        vel_max_down_m_s=float(g("MPC_Z_VEL_MAX_DN")))
    att = (float(g("MC_ROLL_P")), float(g("MC_PITCH_P")), float(g("MC_YAW_P")))
    filt = GyroFilterConfig(float(g("IMU_GYRO_CUTOFF")), float(g("IMU_GYRO_NF0_FRQ")), float(g("IMU_GYRO_NF0_BW")),
                            int(g("IMU_GYRO_DNF_HMC")) if int(g("IMU_GYRO_DNF_EN")) else 0,
                            float(g("IMU_GYRO_DNF_BW")), float(g("IMU_GYRO_DNF_MIN")))
    return dataclasses.replace(base, adrc=adrc, pid=pid, altitude=altitude, attitude_p_1_s=att, gyro_filter=filt,
                               flip_ff_preview_s=float(g("FLIP_FF_PREVIEW")),
                               hover_thrust_est=bool(int(g("MPC_USE_HTE"))))


def commander_config(reg: ParamRegistry, model: Vehicle, rate_hz: float) -> CommanderConfig:
    g = reg.get
    lim = ModeLimits(
        acro_rate_max_rad_s=(math.radians(g("MC_ACRO_R_MAX")), math.radians(g("MC_ACRO_P_MAX")),
                             math.radians(g("MC_ACRO_Y_MAX"))),
        acro_expo=float(g("MC_ACRO_EXPO")), acro_expo_yaw=float(g("MC_ACRO_EXPO_Y")),
        tilt_max_rad=math.radians(g("MPC_MAN_TILT_MAX")), yaw_rate_max_rad_s=defs.YAW_RATE_MAX_RAD_S.default,
        thrust_max_n=4.0 * model.rotor_thrust_max_n, vel_max_up_m_s=float(g("MPC_Z_VEL_MAX_UP")),
        vel_max_down_m_s=float(g("MPC_Z_VEL_MAX_DN")))
    weight = model.mass_kg * model.gravity_m_s2
    tb = model.torque_bounds_nm()
    return CommanderConfig(
        dt_nominal_s=1.0 / rate_hz, dt_min_s=defs.DT_MIN_SAMPLES.default / rate_hz,
        dt_max_s=defs.DT_MAX_SAMPLES.default / rate_hz,
        imu_loss_s=float(g("COM_IMU_LOSS_T")), sim_loss_s=float(g("COM_SIM_LOSS_T")),
        arm_imu_age_s=float(g("COM_ARM_IMU_T")), arm_tilt_max_rad=math.radians(g("COM_ARM_TILT")),
        offboard_loss_s=float(g("COM_OF_LOSS_T")), obl_act=int(g("COM_OBL_ACT")),
        obl_hold_s=float(g("COM_OBL_HOLD_T")), dl_loss_s=float(g("COM_DL_LOSS_T")), dll_act=int(g("NAV_DLL_ACT")),
        sticks_loss_s=defs.STICKS_LOSS_S.default,
        takeoff_alt_m=float(g("MIS_TAKEOFF_ALT")), spoolup_s=float(g("COM_SPOOLUP_TIME")),
        disarm_land_s=float(g("COM_DISARM_LAND")),
        takeoff_speed_m_s=float(g("MPC_TKO_SPEED")), land_speed_m_s=float(g("MPC_LAND_SPEED")),
        flip_rate_max_rad_s=float(g("FLIP_W_MAX")), flip_ramp_s=float(g("FLIP_RAMP_T")),
        flip_elevation_s=float(g("FLIP_ELEV_T")), flip_min_alt_m=float(g("FLIP_MIN_ALT")),
        flip_max_tilt_rad=math.radians(g("FLIP_MAX_TILT")), flip_thrust_frac=float(g("FLIP_THR_FRAC")),
        flip_thrust_elevation=float(g("FLIP_THR_ELEV")),
        flip_ff_preview_s=float(g("FLIP_FF_PREVIEW")),
        flip_accel_max_rad_s2=(tb[0] / model.inertia_kg_m2[0], tb[1] / model.inertia_kg_m2[1],
                               tb[2] / model.inertia_kg_m2[2]), gravity_m_s2=model.gravity_m_s2,
        weight_n=weight, idle_thrust_n=defs.IDLE_THRUST_MG.default * weight, limits=lim)


def build_flight_core(reg: ParamRegistry, base: ControllerConfig, vehicle: Vehicle) -> FlightCore:
    """A new flight core for the registry's values (start-up)."""
    return build.build_core(controller_kind(reg), vehicle, controller_config(reg, base))


def retune(core: FlightCore, cfg: ControllerConfig, kind: str) -> bool:
    """New gains in place through the core's setters, keeping observer and integrator state.

    Returns False when the controller kind changed (the caller swaps the controller).
    """
    ctrl = core.controller
    if kind == "adrc" and isinstance(ctrl, AdrcRateController):
        ctrl.set_gains(build.adrc_gains(cfg.adrc), build.eso_gains(cfg.adrc, cfg.gyro_filter, cfg.rate_hz),
                       build.tone_config(cfg.adrc), build.inertia_lag_s(cfg.adrc))
    elif kind == "pid" and isinstance(ctrl, PidRateController):
        ctrl.set_gains(cfg.pid)
    else:
        return False
    core.altitude.set_gains(cfg.altitude)
    core.set_attitude_gains(build.attitude_gains(cfg))
    core.set_motor_config(build.motor_model_config(cfg.adrc, core.vehicle, cfg.rate_hz))
    core.set_gyro_filter(build.gyro_filter_for(kind, cfg))
    core.thrust_scale_en = cfg.hover_thrust_est
    return True


def apply_param_changes(params: ParamRegistry, c: Commander, controller: ControllerConfig, vehicle: Vehicle) -> None:
    """Retune (or switch) the core and give the commander its config, from the registry's changed values."""
    changed = params.take_changes()
    cfg = controller_config(params, controller)
    kind = controller_kind(params)
    core = c.core
    if not retune(core, cfg, kind):
        core.set_controller(build.make_rate_controller(kind, vehicle, cfg))
        retune(core, cfg, kind)
        log.info("rate controller switched to %s (z %.2f m, vz %.2f m/s)", kind, core.estimator.z_m,
                 core.estimator.vz_m_s)
    c.set_config(commander_config(params, vehicle, controller.rate_hz))
    log.info("parameters applied: %s", ", ".join(changed))
