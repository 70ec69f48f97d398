"""What the commander is configured with: timers, failsafe actions, takeoff and flip settings, stick limits.

Built from the live parameter registry by ``autopilot.params.bind.commander_config`` whenever the registry
moves; no defaults here (they are ``autopilot.params.defs``).
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.commander.modes import ModeLimits


@dataclass(frozen=True)
class CommanderConfig:
    dt_nominal_s: float
    dt_min_s: float
    dt_max_s: float
    imu_loss_s: float  # COM_IMU_LOSS_T (sensor time)
    sim_loss_s: float  # COM_SIM_LOSS_T (wall time)
    arm_imu_age_s: float
    arm_tilt_max_rad: float
    offboard_loss_s: float
    obl_act: int
    obl_hold_s: float
    dl_loss_s: float
    dll_act: int
    sticks_loss_s: float
    takeoff_alt_m: float
    spoolup_s: float
    disarm_land_s: float  # COM_DISARM_LAND: disarm this long after landing (having flown); <= 0 off
    takeoff_speed_m_s: float
    land_speed_m_s: float
    flip_rate_max_rad_s: float
    flip_ramp_s: float
    flip_elevation_s: float
    flip_min_alt_m: float
    flip_max_tilt_rad: float
    flip_thrust_frac: float
    flip_thrust_elevation: float
    flip_ff_preview_s: float
    flip_accel_max_rad_s2: tuple[float, float, float]  # each axis's torque bound over its inertia
    gravity_m_s2: float
    weight_n: float
    idle_thrust_n: float
    limits: ModeLimits

    def control_step(self, gap_s: float) -> tuple[float, float | None]:
        """The control step for a sample ``gap_s`` of sensor time after the last (within COM_IMU_LOSS_T), and
        that sensor time when the step is clamped short of it (samples went missing, the vehicle flew on
        through all of it: the attitude, q_d and a flip's clock still advance by it), else None."""
        # Sensor time has microsecond resolution: rounding keeps dt bit-stable
        # from step to step, so gains that depend on dt are not recomputed.
        gap_s = round(gap_s * 1e6) * 1e-6
        dt = min(max(gap_s, self.dt_min_s), self.dt_max_s)
        return dt, (gap_s if gap_s > dt else None)
