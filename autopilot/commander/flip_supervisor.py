"""Supervision of the onboard flip: its start checks, the queue during a takeoff, its progress and its end.

Owns the flip's state between control steps: the runner of a flip in
progress and the phase last reported (STATUSTEXT ``FLIP: <PHASE>``), the
settle timer that decides ``FLIP: complete, level``, a flip queued during
AUTO.TAKEOFF and its steady-hover timer, and the land-after timer. The
commander keeps the gating that is about its own state (armed, failsafe,
mode) and the mode changes; this module says when they are due. A flip is
refused (in the COMMAND_ACK) when it does not fit the vehicle's authority or
the height its fall will cost; one that turns 30 deg past its command is
aborted to level recovery (LOITER); and ``FLIP: complete, level`` is said
only when the rotation ended within 10 deg of it (autopilot/core/flip_fit.py).
All timers
count sensor time, so a scripted arm-takeoff-flip-land flight is
deterministic in lockstep.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from autopilot.commander.config import CommanderConfig
from autopilot.commander.types import ACCEPTED, CmdResult
from autopilot.core.estimator import Estimator
from autopilot.core.flight_core import Setpoint
from autopilot.core.flip import FlipPhase, FlipSpec
from autopilot.core.flip_fit import RotationWatch, check_flip_fits, gap_trust_s
from autopilot.core.flip_runner import FlipRefused, FlipRunner, check_flip_start, ff_preview_s
from autopilot.core.frames import Vec3, norm, tilt_rad
from autopilot.identity.mav_enums import Result, Severity
from autopilot.identity.px4_modes import FlightMode

FLIP_QUEUE_HOLD_S = 1.0  # settled hover before a queued flip starts (sensor time)
LAND_AFTER_FLIP_S = 2.0  # hover after a flip before landing, when asked to land
FLIP_HOVER_S = 0.4  # HOVER phase of a commanded flip
LEVEL_TILT_RAD = math.radians(3.0)  # after the trajectory: level enough to call the flip complete ...
LEVEL_RATE_RAD_S = 0.5  # ... and still enough
LEVEL_HOLD_S = 0.3  # ... for this long
QUEUE_VZ_M_S = 0.2  # a queued flip waits for |vz| below this ...
QUEUE_Z_ERR_M = 0.3  # ... and the altitude within this of the hold

EmitFn = Callable[[Severity, str], None]


def _check_fits(spec: FlipSpec, altitude_m: float, cfg: CommanderConfig) -> None:
    """The vehicle's authority and the height the flip will cost (autopilot/core/flip_fit.py)."""
    check_flip_fits(spec, cfg.flip_accel_max_rad_s2, altitude_m, cfg.gravity_m_s2,
                    cfg.limits.thrust_max_n / cfg.weight_n)


def flip_spec(cfg: CommanderConfig, axis: int, turns: float, rate_max_rad_s: float, ramp_s: float) -> FlipSpec:
    """The commanded flip with the FLIP_* parameters filling what the command leaves 0; ValueError if invalid."""
    return FlipSpec(axis=axis, turns=turns, rate_max_rad_s=rate_max_rad_s or cfg.flip_rate_max_rad_s,
                    ramp_up_s=ramp_s or cfg.flip_ramp_s, ramp_down_s=ramp_s or cfg.flip_ramp_s,
                    elevation_s=cfg.flip_elevation_s, hover_s=FLIP_HOVER_S,
                    thrust_elevation=cfg.flip_thrust_elevation, thrust_flip=cfg.flip_thrust_frac)


@dataclass(frozen=True, slots=True)
class FlipDone:
    """The flip ended level: hold this height (the start height) in LOITER, then land if asked."""

    z_hold_m: float
    land_after: bool


class FlipSupervisor:
    """One flip at a time, running or queued; events go to ``emit`` (the commander's STATUSTEXT queue)."""

    def __init__(self, emit: EmitFn) -> None:
        self._emit = emit
        self._runner: FlipRunner | None = None
        self._phase: FlipPhase | None = None
        self._watch: RotationWatch | None = None  # the running flip's rotation so far
        self._settle_s = 0.0
        self._queued: tuple[FlipSpec, bool] | None = None
        self.modelled_lag_s = 0.0  # the flight core's motor-model lag, kept current by the commander
        self._wait_s = 0.0
        self._land_after = False
        self._land_at_s: float | None = None  # mode time at which to land after a completed flip
        self._gap_trust_s = math.inf  # the running flip's longest gap in the samples it flies on through

    @property
    def active(self) -> bool:
        return self._runner is not None

    @property
    def busy(self) -> bool:
        """A flip is running or queued: another is refused."""
        return self._runner is not None or self._queued is not None

    @property
    def phase(self) -> FlipPhase | None:
        return self._phase

    def command(self, cfg: CommanderConfig, axis: int, turns: float, rate_max_rad_s: float, ramp_s: float,
                land_after: bool, taking_off: bool, takeoff_z_m: float, home_z_m: float, stable: bool,
                est: Estimator, altitude_m: float) -> CmdResult:
        """A flip command the commander let through (armed, no failsafe): run it now, queue it behind a takeoff
        (``taking_off``, climbing to NED ``takeoff_z_m``), or refuse it with the reason."""
        if self.busy:
            return CmdResult(Result.TEMPORARILY_REJECTED, "Flip denied: a flip is running")
        try:
            spec = flip_spec(cfg, axis, turns, rate_max_rad_s, ramp_s)
        except ValueError as exc:
            return CmdResult(Result.DENIED, f"Flip denied: {exc}")
        if taking_off:
            if takeoff_z_m > home_z_m - cfg.flip_min_alt_m:
                return CmdResult(Result.DENIED, "Flip denied: takeoff altitude below FLIP_MIN_ALT")
            try:  # refused now, in the ACK, if it cannot fit at the takeoff's height (checked again at the start)
                _check_fits(spec, home_z_m - takeoff_z_m, cfg)
            except FlipRefused as exc:
                return CmdResult(Result.DENIED, f"Flip denied: {exc}")
            self.queue(spec, land_after)
            return ACCEPTED
        if not stable:
            return CmdResult(Result.DENIED, "Flip denied: not in stable flight")
        return self.start_now(spec, land_after, est, altitude_m, cfg)

    def queue(self, spec: FlipSpec, land_after: bool) -> None:
        self._queued = (spec, land_after)
        self._emit(Severity.INFO, "FLIP: queued until takeoff completes")

    def start_now(self, spec: FlipSpec, land_after: bool, est: Estimator, altitude_m: float,
                  cfg: CommanderConfig) -> CmdResult:
        """The flip command in stable flight: start it unless the vehicle is tilted or too low."""
        try:
            check_flip_start(est.q, altitude_m, cfg.flip_min_alt_m, cfg.flip_max_tilt_rad)
            _check_fits(spec, altitude_m, cfg)
        except FlipRefused as exc:
            return CmdResult(Result.DENIED, f"Flip denied: {exc}")
        self._start(spec, land_after, est, cfg)
        return ACCEPTED

    def _start(self, spec: FlipSpec, land_after: bool, est: Estimator, cfg: CommanderConfig) -> None:
        # The preview for the rotors as the motor model has them now (a lag told, fitted or estimated).
        self._runner = FlipRunner(spec, est.z_m, est.q, cfg.weight_n,
                                  ff_preview_s(cfg.flip_ff_preview_s, self.modelled_lag_s))
        self._phase = None
        self._settle_s = 0.0
        self._land_after = land_after
        self._watch = RotationWatch(spec)
        self._gap_trust_s = gap_trust_s(cfg.flip_accel_max_rad_s2[spec.axis])
        self._emit(Severity.INFO, f"FLIP: start {spec.turns:+g} turn(s) axis {'rpy'[spec.axis]}")

    def _end(self, text: str, severity: Severity = Severity.INFO) -> None:
        self._runner = None
        self._phase = None
        self._emit(severity, text)

    def on_mode_change(self) -> None:
        """Any mode change aborts a running flip and cancels a pending land-after."""
        if self._runner is not None:
            self._end("FLIP: aborted by mode change", Severity.WARNING)
        self._land_at_s = None

    def on_disarm(self) -> None:
        if self._runner is not None:
            self._end("FLIP: aborted by disarm", Severity.WARNING)
        self._queued = None

    def poll_queue(self, mode: FlightMode, est: Estimator, z_hold_m: float, home_z_m: float,
                   cfg: CommanderConfig, dt: float) -> None:
        """A queued flip starts after FLIP_QUEUE_HOLD_S of settled hover in LOITER (takeoff done);
        any other mode drops it."""
        if self._queued is None:
            return
        if mode != FlightMode.LOITER:
            if mode != FlightMode.TAKEOFF:
                self._queued = None
                self._emit(Severity.WARNING, "FLIP: queued flip dropped (mode change)")
            return
        steady = (tilt_rad(est.q) < cfg.flip_max_tilt_rad and abs(est.vz_m_s) < QUEUE_VZ_M_S
                  and abs(est.z_m - z_hold_m) < QUEUE_Z_ERR_M)
        self._wait_s = self._wait_s + dt if steady else 0.0
        if self._wait_s >= FLIP_QUEUE_HOLD_S:
            spec, land_after = self._queued
            self._queued = None
            self._wait_s = 0.0
            try:
                check_flip_start(est.q, home_z_m - est.z_m, cfg.flip_min_alt_m, cfg.flip_max_tilt_rad)
                _check_fits(spec, home_z_m - est.z_m, cfg)
            except FlipRefused as exc:
                self._emit(Severity.WARNING, f"FLIP: queued flip refused: {exc}")
                return
            self._start(spec, land_after, est, cfg)

    def setpoint(self, sp: Setpoint, est: Estimator, gyro_rad_s: Vec3, dt: float,
                 elapsed: float | None = None) -> FlipDone | None:
        """Fill ``sp`` from the running flip (``active`` must be true) for this sample (gyro ``gyro_rad_s``, a
        control step ``dt`` after the last one, or ``elapsed`` of sensor time when samples went missing),
        reporting each new phase; a FlipDone once the vehicle has stayed level and still after the trajectory,
        or at once when the flip is aborted (over-rotation, or a gap in the samples too long to trust)."""
        assert self._runner is not None and self._watch is not None
        watch = self._watch
        if self._phase is not None:
            # Not the flip's first sample: its clock and its rotation move on by the sensor time since the last
            # one, which a gap makes longer than the control step. The vehicle flew on through the gap with
            # the last command acting: counted with the step (20 ms at most), a 40 ms gap mid-TOP turned
            # 753 deg for 720 and nothing saw it.
            elapsed_s = dt if elapsed is None else elapsed
            self._runner.advance(elapsed_s)
            watch.update(gyro_rad_s, elapsed_s, est.last_gyro_rad_s)
        if elapsed is not None and elapsed > self._gap_trust_s:  # the count may be off by more than 10 deg
            done = FlipDone(self._runner.z_hold_m, False)
            self._end(f"FLIP: aborted, IMU gap {elapsed * 1000:.0f} ms, {watch.text()}", Severity.WARNING)
            return done
        if watch.over:  # turned 30 deg past the command: level recovery (LOITER), no land-after
            done = FlipDone(self._runner.z_hold_m, False)
            self._end(f"FLIP: aborted, over-rotation {watch.text()}", Severity.WARNING)
            return done
        phase = self._runner.setpoint(sp)
        if phase != self._phase:
            self._phase = phase
            self._emit(Severity.INFO, f"FLIP: {phase.name}")
        if phase != FlipPhase.DONE:
            return None
        settled = tilt_rad(est.q) < LEVEL_TILT_RAD and norm(est.last_gyro_rad_s) < LEVEL_RATE_RAD_S
        self._settle_s = self._settle_s + dt if settled else 0.0
        if self._settle_s < LEVEL_HOLD_S:
            return None
        done = FlipDone(self._runner.z_hold_m, self._land_after)
        if watch.within:
            self._end("FLIP: complete, level")
        else:  # level again, but the rotation missed the command by more than 10 deg
            self._end(f"FLIP: ended level, rotation {watch.text()}", Severity.WARNING)
        return done

    def land_later(self, done: FlipDone, mode_t_s: float) -> None:
        """After the commander entered LOITER for ``done``: land LAND_AFTER_FLIP_S later if asked."""
        self._land_at_s = mode_t_s + LAND_AFTER_FLIP_S if done.land_after else None

    def land_due(self, mode: FlightMode, mode_t_s: float) -> bool:
        """The land-after hover is over (still in LOITER): time to land, once."""
        if self._land_at_s is not None and mode == FlightMode.LOITER and mode_t_s >= self._land_at_s:
            self._land_at_s = None
            return True
        return False
