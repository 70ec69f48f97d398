"""Multiple-flip trajectory generator (paper sec 4.2, eq 14 with the errata).

Five phases on one body axis: ELEVATION (w_d = 0, climb to gain margin),
INCREASE (ramp w_d up: w_max / D2 * (t - T1), not (t - T0)), TOP (hold
w_max), DECREASE (ramp down), HOVER (w_d = 0, recover level and hold).
The hold time follows from the number of turns so that the integral of w_d
is exactly 2 pi N; the paper's own times (T3 = 0.983 s, not 0.0983) can be
given explicitly instead and then integrate to 12.558 rad, 0.48 deg short of
4 pi, which is why attitude error is measured against q_d, not level.

Negative turns rotate the other way (a back-flip is negative pitch). The
generator is a pure function of time since the start of the maneuver.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from autopilot.core.frames import ZERO3, Vec3

# Altitude lost by a flip: from the height where the rotation starts (T1) to the lowest point until this long
# after it ends (T4 + 1 s). The offline metrics, the campaign, the demo's summary and `gcs flip` all use it.
ALTITUDE_AFTER_ROTATION_S = 1.0


class FlipPhase(enum.IntEnum):
    ELEVATION = 0
    INCREASE = 1
    TOP = 2
    DECREASE = 3
    HOVER = 4
    DONE = 5


@dataclass(frozen=True, slots=True)
class FlipSpec:
    axis: int  # 0 roll, 1 pitch, 2 yaw (body FRD)
    turns: float  # signed; sign is the direction
    rate_max_rad_s: float
    ramp_up_s: float  # D2 = T2 - T1
    ramp_down_s: float  # D4 = T4 - T3
    elevation_s: float  # T1 - T0
    hover_s: float  # T5 - T4
    thrust_elevation: float  # collective, multiples of m g
    thrust_flip: float  # collective during the rotation, multiples of m g
    top_s: float | None = None  # explicit hold (T3 - T2); None = from turns

    def __post_init__(self) -> None:
        if self.axis not in (0, 1, 2):
            raise ValueError(f"flip axis must be 0, 1 or 2, got {self.axis}")
        for name in ("rate_max_rad_s", "ramp_up_s", "ramp_down_s"):
            if not (getattr(self, name) > 0.0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"flip {name} must be positive and finite")
        for name in ("elevation_s", "hover_s"):
            if not (getattr(self, name) >= 0.0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"flip {name} must be >= 0 and finite")
        if self.top_s is not None and not (self.top_s >= 0.0 and math.isfinite(self.top_s)):
            raise ValueError("flip top_s must be >= 0 and finite")
        for name in ("thrust_elevation", "thrust_flip"):
            if not (0.0 <= getattr(self, name) <= 5.0):
                raise ValueError(f"flip {name} must be in [0, 5] m g")
        if not (math.isfinite(self.turns) and self.turns != 0.0 and abs(self.turns) <= 10.0):
            raise ValueError(f"flip turns must be non-zero and at most 10, got {self.turns}")
        if self.hold_s < 0.0:
            raise ValueError(
                f"{abs(self.turns)} turn(s) at {self.rate_max_rad_s} rad/s are shorter than the ramps; "
                "lower rate_max_rad_s or the ramp times")

    @property
    def hold_s(self) -> float:
        if self.top_s is not None:
            return self.top_s
        angle = 2.0 * math.pi * abs(self.turns)
        return angle / self.rate_max_rad_s - 0.5 * (self.ramp_up_s + self.ramp_down_s)

    def times_s(self) -> tuple[float, float, float, float, float, float]:
        """T0..T5 of eq 14."""
        t1 = self.elevation_s
        t2 = t1 + self.ramp_up_s
        t3 = t2 + self.hold_s
        t4 = t3 + self.ramp_down_s
        return (0.0, t1, t2, t3, t4, t4 + self.hover_s)

    @property
    def total_angle_rad(self) -> float:
        return math.copysign(self.rate_max_rad_s * (0.5 * (self.ramp_up_s + self.ramp_down_s) + self.hold_s),
                             self.turns)


# Sec 4.2's double flip as this project flies it: w_max 26 rad/s and the paper's times (0.5 s elevation,
# 0.2 s ramps, 0.417 s hover; the hold follows from the turns); the collective per phase (1.8 m g climbing,
# 0.2 m g rotating) is ours, the paper gives none. The FLIP_* parameters default to it, but for FLIP_THR_FRAC: a
# real vehicle rotates at 0.4 m g, its rotors kept spinning through the top (params/defs.py, docs/method.md).
DOUBLE_FLIP = FlipSpec(axis=1, turns=2.0, rate_max_rad_s=26.0, ramp_up_s=0.2, ramp_down_s=0.2, elevation_s=0.5,
                       hover_s=0.417, thrust_elevation=1.8, thrust_flip=0.2)


@dataclass(frozen=True, slots=True)
class FlipSample:
    phase: FlipPhase
    rate_d_rad_s: Vec3
    rate_d_dot_rad_s2: Vec3
    thrust_mg: float  # collective as a multiple of m g; NaN in HOVER = altitude hold


class FlipTrajectory:
    """Eq 14 evaluated at time t since the maneuver started."""

    __slots__ = ("spec", "_t", "_sign")

    def __init__(self, spec: FlipSpec) -> None:
        self.spec = spec
        self._t = spec.times_s()
        self._sign = 1.0 if spec.turns > 0 else -1.0

    @property
    def end_of_rotation_s(self) -> float:
        return self._t[4]

    @property
    def duration_s(self) -> float:
        return self._t[5]

    def _vec(self, v: float) -> Vec3:
        a = self.spec.axis
        return (v if a == 0 else 0.0, v if a == 1 else 0.0, v if a == 2 else 0.0)

    def sample(self, t_s: float) -> FlipSample:
        s = self.spec
        t0, t1, t2, t3, t4, t5 = self._t
        w = s.rate_max_rad_s * self._sign
        if t_s < t1:
            return FlipSample(FlipPhase.ELEVATION, ZERO3, ZERO3, s.thrust_elevation)
        if t_s < t2:
            slope = w / s.ramp_up_s
            return FlipSample(FlipPhase.INCREASE, self._vec(slope * (t_s - t1)), self._vec(slope), s.thrust_flip)
        if t_s < t3:
            return FlipSample(FlipPhase.TOP, self._vec(w), ZERO3, s.thrust_flip)
        if t_s < t4:
            slope = w / s.ramp_down_s
            return FlipSample(FlipPhase.DECREASE, self._vec(w - slope * (t_s - t3)), self._vec(-slope),
                              s.thrust_flip)
        phase = FlipPhase.HOVER if t_s < t5 else FlipPhase.DONE
        return FlipSample(phase, ZERO3, ZERO3, math.nan)
