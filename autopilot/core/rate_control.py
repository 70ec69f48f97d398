"""Rate controllers behind one interface, and the paper's: ADRC = ESO (eq 8) + bounded quaternion law (eqs 9-11).

Every rate controller takes a ``RateInput`` (attitude and rate estimates, the
reference q_d, w_d, w_d_dot) and returns a torque command in body FRD,
bounded by the vehicle's per-axis torque limits, and is told the torque the
allocator actually delivered. Swapping one object swaps the controller in
every comparison (offline loop, daemon, evaluation); the PID baseline behind
the same interface is ``autopilot.core.pid``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from autopilot.core.adrc import AdrcGains, adrc_torque
from autopilot.core.eso import Eso, EsoGains
from autopilot.core.frames import Quat, Vec3
from autopilot.core.inertia_estimate import InertiaEstimate
from autopilot.core.tone import ToneConfig, ToneTracker


@dataclass(slots=True)
class RateInput:
    q: Quat  # estimated attitude, body -> NED
    rate_rad_s: Vec3  # measured body rate (gyro)
    q_d: Quat  # desired attitude from the reference generator
    rate_d_rad_s: Vec3  # w_d, desired body rate
    rate_d_dot_rad_s2: Vec3  # w_d_dot
    # The observer's torque input comes from measured rotor speeds (ESC telemetry), not the motor model alone:
    # only then is what zeta^ keeps of w_d_dot the inertia's (autopilot/core/inertia_estimate.py).
    torque_measured: bool = False


class RateController(Protocol):
    @property
    def zeta_hat_nm(self) -> Vec3:
        """The disturbance estimate, N m (zero for a controller without an observer)."""

    @property
    def rate_hat_rad_s(self) -> Vec3 | None:
        """The observer's body-rate estimate, or None without an observer."""

    def update(self, inp: RateInput, dt_s: float) -> Vec3: ...

    def push_delivered(self, allocated_nm: Vec3, acting_nm: Vec3) -> None:
        """allocated: what the allocator could fit (saturation); acting: what the rotors
        are predicted to produce over the coming interval (motor lag and delay)."""

    def reset(self, rate_rad_s: Vec3) -> None: ...


class AdrcRateController:
    """The paper's controller: ESO estimate of zeta, then the bounded law; a tone found in zeta^
    (autopilot/core/tone.py) becomes the observer's internal model."""

    __slots__ = ("inertia_kg_m2", "torque_max_nm", "gains", "eso", "tone", "inertia_est")

    def __init__(self, inertia_kg_m2: Vec3, torque_max_nm: Vec3, gains: AdrcGains, eso_gains: EsoGains,
                 tone: ToneConfig | None = None, inertia_lag_s: float | None = None) -> None:
        self.inertia_kg_m2 = inertia_kg_m2
        # inertia_lag_s: learn J in flight (autopilot/core/inertia_estimate.py), its regressor w_d_dot delayed
        # by this much; None: fly the configured J.
        self.inertia_est = InertiaEstimate(inertia_kg_m2, inertia_lag_s) if inertia_lag_s is not None else None
        self.torque_max_nm = torque_max_nm
        self.gains = gains
        self.eso = Eso(inertia_kg_m2, eso_gains)
        self.tone = ToneTracker(tone) if tone is not None and tone.enabled and eso_gains.order == 3 else None

    @property
    def zeta_hat_nm(self) -> Vec3:
        return self.eso.zeta_hat_nm

    @property
    def rate_hat_rad_s(self) -> Vec3 | None:
        return self.eso.rate_hat

    def set_gains(self, gains: AdrcGains, eso_gains: EsoGains, tone: ToneConfig | None = None,
                  inertia_lag_s: float | None = None) -> None:
        """New law, observer, tone-tracker and inertia-estimate settings at a step boundary, keeping the
        observer's estimates and what the inertia estimate has learnt while it stays on."""
        self.gains = gains
        est = self.inertia_est
        if inertia_lag_s is None and est is not None:  # off: back to the configured J
            self.inertia_est = None
            self.inertia_kg_m2 = est.j0
            self.eso.set_inertia(est.j0)
        elif inertia_lag_s is not None and est is None:
            self.inertia_est = InertiaEstimate(self.inertia_kg_m2, inertia_lag_s)
        elif inertia_lag_s is not None and est is not None:
            est.set_lag(inertia_lag_s)
        self.eso.set_gains(eso_gains)
        if tone is None or not tone.enabled or eso_gains.order != 3:
            self.tone = None
            self.eso.set_tones((0.0, 0.0, 0.0))
        elif self.tone is None or self.tone.cfg != tone:
            self.tone = ToneTracker(tone)

    def update(self, inp: RateInput, dt_s: float) -> Vec3:
        eso = self.eso
        est = self.inertia_est
        if est is not None and inp.torque_measured and est.update(inp.rate_d_dot_rad_s2, dt_s):
            # From the last step's zeta^, before this one: the observer then steps on the new J throughout.
            j = est.learn(eso.zeta_slow_rad_s2)
            if j is not None:
                eso.set_inertia(j)
                self.inertia_kg_m2 = j
        zeta = eso.update(inp.rate_rad_s, dt_s)
        if self.tone is not None:
            tones = self.tone.update(eso.zeta_hat_nm, self.inertia_kg_m2, dt_s)
            if tones != eso.tones_rad_s:
                eso.set_tones(tones)
        # Behind a gyro filter the law acts on the rate the observer predicts across the filter's delay.
        rate = eso.rate_ahead_rad_s if eso.predicts_rate else inp.rate_rad_s
        return adrc_torque(inp.q, rate, inp.q_d, inp.rate_d_rad_s, inp.rate_d_dot_rad_s2,
                           zeta, self.inertia_kg_m2, self.torque_max_nm, self.gains)

    def push_delivered(self, allocated_nm: Vec3, acting_nm: Vec3) -> None:
        self.eso.tau_input_nm = acting_nm  # Eso.push_delivered's one store, without its call (every step)

    def reset(self, rate_rad_s: Vec3) -> None:
        self.eso.reset(rate_rad_s)
        if self.tone is not None:
            self.tone.reset()
        if self.inertia_est is not None:
            self.inertia_est.reset()
