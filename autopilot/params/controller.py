"""The controller's configuration (config/controller.yaml): typed, with every default and bound from ``defs``.

paper-notes suggests lambda 15-25 1/s, rho ~15 1/s, N ~250 rad/s^2 and
w_o 200-300 rad/s at 500 Hz. Our defaults are higher (lambda 60, rho 25,
w_o 400 with the third-order ESO), chosen by sweeping the committed
scenarios: they keep the lag-and-delay flip inside its limits while halving
the error under the N m disturbance. PID baseline: P equal to ADRC's
lambda (the same rate-loop bandwidth, so the comparison isolates what the
observer adds over integral action), I and D picked for the lowest RMS
rate error on the nominal lag-free flip (D = 0: derivative on measurement
fights the flip's ramps).
The daemon overlays live parameter values (``bind.controller_config``) on top;
``build.build_core`` turns a config into a flight core.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from autopilot.config.schema import FieldSpec, field_of, from_mapping
from autopilot.config.yaml_files import load_yaml
from autopilot.core.altitude import AltitudeGains
from autopilot.core.frames import Vec3
from autopilot.core.gyro_filter import GyroFilterConfig
from autopilot.core.pid import PidGains
from autopilot.params import defs

_A = defs.ADRC_FIELDS


@dataclass(frozen=True)
class AdrcConfig:
    lambda_1_s: float = field_of(_A["lambda_1_s"])
    rho_1_s: float = field_of(_A["rho_1_s"])
    sat_n_rad_s2: float = field_of(_A["sat_n_rad_s2"])
    eso_bandwidth_rad_s: float = field_of(_A["eso_bandwidth_rad_s"])
    eso_order: int = field_of(_A["eso_order"])
    eso_predict_samples: float = field_of(_A["eso_predict_samples"])
    motor_tau_s: float = field_of(_A["motor_tau_s"])
    motor_delay_steps: int = field_of(_A["motor_delay_steps"])
    motor_lead_tau_s: float | None = field_of(_A["motor_lead_tau_s"])
    motor_lead_gain_max: float = field_of(_A["motor_lead_gain_max"])
    estimate_lag: bool = field_of(_A["estimate_lag"])
    tone_enabled: bool = field_of(_A["tone_enabled"])
    tone_f_min_hz: float = field_of(_A["tone_f_min_hz"])
    tone_f_max_hz: float = field_of(_A["tone_f_max_hz"])
    tone_amp_min_rad_s2: float = field_of(_A["tone_amp_min_rad_s2"])
    inertia_est: bool = field_of(_A["inertia_est"])
    tone_lag_s: float = field_of(_A["tone_lag_s"])


@dataclass(frozen=True)
class ControllerConfig:
    rate_hz: float = field_of(defs.CONTROLLER_RATE_HZ)
    adrc: AdrcConfig = field_of(FieldSpec(AdrcConfig()))
    pid: PidGains = field_of(FieldSpec(from_mapping(PidGains, {}, fields=defs.PID_FIELDS), fields=defs.PID_FIELDS))
    altitude: AltitudeGains = field_of(FieldSpec(from_mapping(AltitudeGains, {}, fields=defs.ALTITUDE_FIELDS),
                                                 fields=defs.ALTITUDE_FIELDS))
    gyro_filter: GyroFilterConfig = field_of(FieldSpec(
        from_mapping(GyroFilterConfig, {}, fields=defs.GYRO_FILTER_FIELDS), fields=defs.GYRO_FILTER_FIELDS))
    pid_gyro_filter: GyroFilterConfig = field_of(FieldSpec(
        from_mapping(GyroFilterConfig, {}, fields=defs.PID_GYRO_FILTER_FIELDS), fields=defs.PID_GYRO_FILTER_FIELDS))
    flip_ff_preview_s: float = field_of(defs.FLIP_FF_PREVIEW)
    hover_thrust_est: bool = field_of(defs.HOVER_THRUST_EST)
    attitude_p_1_s: Vec3 = field_of(defs.ATTITUDE_P)
    attitude_rate_max_rad_s: Vec3 = field_of(defs.ATTITUDE_RATE_MAX)


def load_controller_config(path: str | Path) -> ControllerConfig:
    return load_yaml(ControllerConfig, path)
