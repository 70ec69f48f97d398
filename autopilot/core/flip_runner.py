"""The onboard flip as a sequence of core setpoints (paper sec 4.2).

``FlipRunner`` turns the eq 14 trajectory into ``Setpoint``s: ELEVATION
climbs at a fixed collective with w_d = 0, INCREASE/TOP/DECREASE track w_d
at the cut collective, HOVER holds w_d = 0 (q_d still the integral of w_d,
as in the paper) with altitude hold back at the start height, and after the
trajectory the runner recovers level (yaw kept) and keeps holding altitude.
The same runner serves the offline loop and the daemon's flip command.
"""

from __future__ import annotations

import math

from autopilot.core.flight_core import RefKind, Setpoint, ThrustKind
from autopilot.core.flip import FlipPhase, FlipSpec, FlipTrajectory
from autopilot.core.frames import Quat, q_from_euler, q_to_euler, tilt_rad


class FlipRefused(ValueError):
    """The flip cannot start now; the message says why."""


def check_flip_start(q: Quat, altitude_m: float, min_altitude_m: float, max_tilt_rad: float) -> None:
    """Raise FlipRefused unless the vehicle is near level and high enough (paper-notes)."""
    tilt = tilt_rad(q)
    if not math.isfinite(tilt) or tilt > max_tilt_rad:
        raise FlipRefused(f"not level: tilt {math.degrees(tilt):.1f} deg > {math.degrees(max_tilt_rad):.1f} deg")
    if not (altitude_m >= min_altitude_m):
        raise FlipRefused(f"too low: {altitude_m:.2f} m < {min_altitude_m:.2f} m")


def ff_preview_s(preview_s: float, motor_tau_s: float) -> float:
    """The feed-forward preview a flip flies with: FLIP_FF_PREVIEW for rotors the controller models with a
    lag, none for rotors it takes as instant (they answer in the step; a preview there only comes early:
    peak error 1.17 against 0.13 rad/s on the lag-free double flip)."""
    return preview_s if motor_tau_s > 0.0 else 0.0


class FlipRunner:
    __slots__ = ("trajectory", "t_s", "z_hold_m", "weight_n", "_level", "ff_preview_s")

    def __init__(self, spec: FlipSpec, z_start_m: float, q_start: Quat, weight_n: float,
                 ff_preview_s: float = 0.0) -> None:
        self.trajectory = FlipTrajectory(spec)
        # The angular acceleration fed forward is the trajectory's this far ahead (FLIP_FF_PREVIEW): the
        # rotors need ~10-20 ms to build a ramp's torque (their lag, their motors' torque limit), so a
        # feed-forward on time arrives late at every corner of eq 14's w_d. q_d still integrates w_d now.
        self.ff_preview_s = ff_preview_s
        self.t_s = 0.0
        self.z_hold_m = z_start_m
        self.weight_n = weight_n
        yaw = q_to_euler(q_start)[2]
        self._level = q_from_euler(0.0, 0.0, yaw)

    @property
    def phase(self) -> FlipPhase:
        return self.trajectory.sample(self.t_s).phase

    def setpoint(self, sp: Setpoint) -> FlipPhase:
        """Fill ``sp`` for the current time; returns the phase. Call ``advance`` after the step."""
        s = self.trajectory.sample(self.t_s)
        if s.phase == FlipPhase.DONE:
            sp.ref = RefKind.ATTITUDE
            sp.q_target = self._level
            sp.thrust = ThrustKind.ALTITUDE
            sp.z_sp_m = self.z_hold_m
        elif s.phase == FlipPhase.HOVER:
            sp.ref = RefKind.RATE
            sp.rate_rad_s = s.rate_d_rad_s
            sp.rate_dot_rad_s2 = s.rate_d_dot_rad_s2
            sp.thrust = ThrustKind.ALTITUDE
            sp.z_sp_m = self.z_hold_m
        else:
            sp.ref = RefKind.RATE
            sp.rate_rad_s = s.rate_d_rad_s
            sp.rate_dot_rad_s2 = (self.trajectory.sample(self.t_s + self.ff_preview_s).rate_d_dot_rad_s2
                                  if self.ff_preview_s > 0.0 else s.rate_d_dot_rad_s2)
            sp.thrust = ThrustKind.DIRECT
            sp.thrust_n = s.thrust_mg * self.weight_n
        sp.motors_on = True
        return s.phase

    def advance(self, dt_s: float) -> None:
        self.t_s += dt_s
