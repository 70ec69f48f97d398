"""The core's objects made from a controller config and a vehicle model: the gains, the rate controller,
the whole flight core. What every flight uses (daemon, offline loop, tests); the values come from the
config, and what it does not carry from ``defs``.
"""

from __future__ import annotations

import math

from autopilot.config.schema import from_mapping
from autopilot.core.adrc import AdrcGains
from autopilot.core.altitude import AltitudeController
from autopilot.core.eso import EsoGains
from autopilot.core.estimator import Estimator, EstimatorGains
from autopilot.core.flight_core import AttitudeLoopGains, FlightCore
from autopilot.core.gyro_filter import GyroFilterConfig, lowpass_delay_s
from autopilot.core.motor_model import MotorModelConfig
from autopilot.core.pid import PidRateController
from autopilot.core.rate_control import AdrcRateController, RateController
from autopilot.core.tone import ToneConfig
from autopilot.core.vehicle import Vehicle
from autopilot.params import defs
from autopilot.params.controller import AdrcConfig, ControllerConfig


def adrc_gains(a: AdrcConfig) -> AdrcGains:
    return AdrcGains(a.lambda_1_s, a.rho_1_s, a.sat_n_rad_s2)


def eso_gains(a: AdrcConfig, filt: GyroFilterConfig | None = None, rate_hz: float = 0.0) -> EsoGains:
    """The observer's gains; behind a gyro low-pass, its delay (``filt`` at ``rate_hz``) to predict across."""
    delay = lowpass_delay_s(filt.cutoff_hz, rate_hz) if filt is not None and rate_hz > 0.0 else 0.0
    # A locked tone is cancelled ADRC_TONE_LAG ahead, what the rotors take to answer after the lead; rotors the
    # model takes as instant answer at once. Eq 12 at 1.5 N m, realistic vehicle, flip at 0.4 m g, seeds 1-3:
    # 15 ms flies RMS 0.29 rad/s with ESC telemetry and 0.37 without (8 ms 0.58 / 0.51, 12 ms 0.33 / 0.43,
    # 18 ms 0.32 / 0.37, 25 ms 0.52 / 0.41, 35 ms 0.85 / 0.79). At 0.2 m g the rotors idling near standstill
    # answered slower and 25 ms flew best; the idealised vehicle's controller keeps 25 ms.
    tone_lag = a.tone_lag_s if a.motor_tau_s > 0.0 else 0.0
    return EsoGains(a.eso_bandwidth_rad_s, a.eso_order, a.eso_predict_samples, delay, tone_lag)


def tone_config(a: AdrcConfig) -> ToneConfig:
    return ToneConfig(a.tone_enabled, a.tone_f_min_hz, a.tone_f_max_hz, a.tone_amp_min_rad_s2)


def estimator_gains(gravity_m_s2: float) -> EstimatorGains:
    return from_mapping(EstimatorGains, {"gravity_m_s2": gravity_m_s2}, fields=defs.ESTIMATOR_FIELDS)


def attitude_gains(cfg: ControllerConfig) -> AttitudeLoopGains:
    return AttitudeLoopGains(cfg.attitude_p_1_s, cfg.attitude_rate_max_rad_s)


def motor_torque_max_nm(model: Vehicle) -> float:
    """The vehicle file's motor torque limit, Kt (I_max - I0) with Kt = 60 / (2 pi Kv); 0 for the idealised
    rotor (``kv_rpm_v`` 0)."""
    m = model.motor
    return 60.0 / (2.0 * math.pi * m.kv_rpm_v) * (m.current_max_a - m.no_load_current_a) if m.kv_rpm_v > 0.0 else 0.0


def motor_model_config(a: AdrcConfig, model: Vehicle, rate_hz: float) -> MotorModelConfig:
    return MotorModelConfig(a.motor_tau_s, a.motor_delay_steps, a.motor_lead_tau_s, model.rotor_inertia_kg_m2,
                            model.rotor_speed_max_rad_s, model.torque_coef_m, defs.MOTOR_YAW_FILTER_SCALE.default,
                            motor_torque_max_nm(model), model.torque_coef_m * model.thrust_coef_n_s2,
                            model.motor.esc_brake, round(model.esc_telemetry.delay_s * rate_hz), bool(a.estimate_lag),
                            a.motor_lead_gain_max)


def inertia_lag_s(a: AdrcConfig) -> float | None:
    """The in-flight inertia estimate's regressor delay, the modelled rotor lag; None: the estimate is off."""
    return a.motor_tau_s if a.inertia_est else None


def make_rate_controller(kind: str, model: Vehicle, cfg: ControllerConfig) -> RateController:
    torque_max = model.torque_bounds_nm()
    if kind == "adrc":
        return AdrcRateController(model.inertia_kg_m2, torque_max, adrc_gains(cfg.adrc),
                                  eso_gains(cfg.adrc, cfg.gyro_filter, cfg.rate_hz), tone_config(cfg.adrc),
                                  inertia_lag_s(cfg.adrc))
    if kind == "pid":
        return PidRateController(model.inertia_kg_m2, torque_max, cfg.pid)
    raise ValueError(f"unknown controller {kind!r} (adrc or pid)")


def gyro_filter_for(kind: str, cfg: ControllerConfig) -> GyroFilterConfig:
    """ADRC's filters are the IMU_GYRO_* parameters; the PID baseline has its own (none by default, defs)."""
    return cfg.pid_gyro_filter if kind == "pid" else cfg.gyro_filter


def build_core(kind: str, model: Vehicle, cfg: ControllerConfig) -> FlightCore:
    return FlightCore(
        vehicle=model,
        controller=make_rate_controller(kind, model, cfg),
        altitude=AltitudeController(cfg.altitude, model.mass_kg, model.gravity_m_s2),
        estimator=Estimator(estimator_gains(model.gravity_m_s2)),
        attitude_gains=attitude_gains(cfg),
        motor_config=motor_model_config(cfg.adrc, model, cfg.rate_hz),
        gyro_filter=gyro_filter_for(kind, cfg),
        thrust_scale_en=cfg.hover_thrust_est,
    )
