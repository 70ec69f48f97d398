"""An online estimate of the rotor lag from the commanded torque and the measured angular acceleration.

Not in the paper. The observer is fed the torque the rotors are predicted to
deliver (autopilot/core/motor_model.py); a lag it is not told of reads as a
disturbance that moves with every torque change, and ADRC then loses to the
PID (issue 13). Without ESC telemetry and without a configured lag
(ADRC_MOTOR_TAU 0), the lag is estimated in flight, as Smeur's adaptive INDI
estimates its control effectiveness from the same two signals.

Multiple models. For each candidate time constant tau_i (0 to 60 ms) the
allocated roll and pitch torque goes through the gyro's low-pass (so it is
timed as the filtered gyro is, autopilot/core/gyro_filter.py) and a
first-order lag: x_i. Over one step the filtered rate moves by
dt (x_i + zeta) / J; its second difference cancels the slowly moving
disturbance zeta:

    d(k) = (y(k) - y(k-1)) - (y(k-1) - y(k-2)) = dt / J (x_i(k-1) - x_i(k-2))

Each candidate's squared miss is averaged over ``memory_s`` of flight; the
best one is used once the torque has moved enough to tell them apart (the
candidates' predictions spread by more than ``evidence`` times the spread the
gyro alone gives), and kept until another does clearly better (a margin
against flapping between neighbours). In hover nothing moves the torque and
the estimate waits: the first seconds of a flip's ramp decide it. Neither
channel decides before a memory's worth of samples (``WARMUP_S``): on the
campaign's airborne start the altitude hold's first collective step, a
braking ESC's fast spin-down, once picked 0 ms after 0.07 s, and a 15-18 ms
rotor flown as instant tumbled (RMS 10-25 rad/s).
"""

from __future__ import annotations

import math
from collections import deque

from autopilot.core.frames import Vec3
from autopilot.core.gyro_filter import lowpass_coefficients
from autopilot.core.thrust_lag import CUTOFF_HZ as THRUST_CUTOFF_HZ
from autopilot.core.thrust_lag import ThrustLagScore

CANDIDATES_S = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06)
PRIOR_S = 0.02  # with no lag configured, until the evidence decides: a hobby rotor's (instant ones tumble)
MEMORY_S = 0.3  # the misses' averaging time
SWITCH_MARGIN = 0.7  # another candidate takes over once its mean miss is below this x the chosen one's
WARMUP_S = MEMORY_S  # no choice before the misses' average has a memory's worth of flight in it
EVIDENCE = 20.0  # the torque's effect must stand this many times above the best candidate's miss


class LagEstimator:
    """Candidate lags for roll and pitch, scored on the filtered gyro's second differences."""

    __slots__ = ("candidates_s", "_inv_j", "_lp", "_s", "_x", "_xp", "_y1", "_y2", "_score", "_spread", "_alpha",
                 "_dt_s", "_keep", "choice", "_n", "_tf", "_cache", "_thrust", "_lp_z")

    def __init__(self, inertia_kg_m2: Vec3, prior_s: float = 0.0) -> None:
        """``prior_s``: the configured lag, flown until the evidence decides (0: none configured, PRIOR_S)."""
        prior = prior_s if prior_s > 0.0 else PRIOR_S
        self.candidates_s = tuple(sorted(set(CANDIDATES_S) | {prior}))
        self._inv_j = (1.0 / inertia_kg_m2[0], 1.0 / inertia_kg_m2[1])
        self._lp = self._lp_z = (1.0, 0.0, 0.0, 0.0, 0.0)
        self._dt_s = -1.0
        self._alpha: list[float] = []
        self._keep = 0.0
        self._cache: dict[float, tuple[list[float], float, tuple[float, float, float, float, float]]] = {}
        self.choice = self.candidates_s.index(prior)  # the prior until the evidence decides
        self._thrust = ThrustLagScore(len(self.candidates_s))
        self.reset()

    @property
    def lag_s(self) -> float:
        """The estimated rotor time constant (the prior's until the evidence decides)."""
        return self.candidates_s[self.choice]

    def reset(self) -> None:
        n = len(self.candidates_s)
        self._s = (0.0,) * 8  # the torque low-pass: x[n-1], x[n-2], y[n-1], y[n-2] per axis (roll, pitch)
        self._tf = (0.0, 0.0)
        self._x = [0.0] * (2 * n)
        self._xp = [0.0] * (2 * n)
        self._y1: tuple[float, float] | None = None
        self._y2: tuple[float, float] | None = None
        self._score = [0.0] * n
        self._spread = 0.0
        self._n = 0
        self._thrust.reset()

    def retune(self, dt_s: float, lowpass: tuple[float, float, float, float, float]) -> None:
        """Coefficients for ``dt_s`` (cached: a lossy link alternates between one and two periods)."""
        self._lp = lowpass
        hit = self._cache.get(dt_s)
        if hit is None:
            if len(self._cache) >= 16:
                self._cache.clear()
            hit = self._cache[dt_s] = ([1.0 if t <= 0.0 else 1.0 - math.exp(-dt_s / t) for t in self.candidates_s],
                                       math.exp(-dt_s / MEMORY_S), lowpass_coefficients(THRUST_CUTOFF_HZ, 1.0 / dt_s))
        self._alpha, self._keep, self._lp_z = hit
        self._dt_s = dt_s

    def push_torque(self, torque_nm: Vec3) -> None:
        """The torque the allocator fitted for the coming interval (before any modelled lag)."""
        # The gyro's low-pass, direct form I as there; in full, for its pass-through (1, 0, 0, 0, 0) too.
        b0, b1, b2, a1, a2 = self._lp
        x0, x1 = torque_nm[0], torque_nm[1]
        p0, q0, r0, t0, p1, q1, r1, t1 = self._s
        y0 = b0 * x0 + b1 * p0 + b2 * q0 - a1 * r0 - a2 * t0
        y1 = b0 * x1 + b1 * p1 + b2 * q1 - a1 * r1 - a2 * t1
        self._s = (x0, p0, y0, r0, x1, p1, y1, r1)
        self._tf = (y0, y1)

    def push_motors(self, cmd: tuple[float, float, float, float]) -> None:
        """The motor commands sent this step (the collective channel, autopilot/core/thrust_lag.py)."""
        self._thrust.push_motors(cmd)

    def update(self, rate_f_rad_s: Vec3, accel_z_m_s2: float = math.nan) -> bool:
        """One filtered gyro sample, at the end of the interval the last pushed torque acted over, and the
        same sample's specific force along body z (nan: none). True when the choice changed.

        Roll and pitch decide once their torque has told the candidates apart; until then the collective
        does, from the climb that comes before a flip's rotation (the two never take turns)."""
        y = (rate_f_rad_s[0], rate_f_rad_s[1])
        y1, y2 = self._y1, self._y2
        x, xp = self._x, self._xp
        changed = False
        # First the candidates take the torque of the interval this sample ends (pushed last step): then
        # x - xp is the change from the interval before it to this one, which the second difference sees.
        tx, ty = self._tf
        for i, a in enumerate(self._alpha):
            j = 2 * i
            xp[j], xp[j + 1] = x[j], x[j + 1]
            x[j] += a * (tx - x[j])
            x[j + 1] += a * (ty - x[j + 1])
        if y1 is not None and y2 is not None:
            h = self._dt_s
            ix, iy = self._inv_j
            dx = (y[0] - y1[0]) - (y1[0] - y2[0])
            dy = (y[1] - y1[1]) - (y1[1] - y2[1])
            keep = self._keep
            lo = hi = 0.0
            score = self._score
            for i in range(len(score)):
                j = 2 * i
                px = h * ix * (x[j] - xp[j])
                py = h * iy * (x[j + 1] - xp[j + 1])
                ex, ey = dx - px, dy - py
                score[i] = keep * score[i] + (ex * ex + ey * ey)
                if i == 0:
                    lo = hi = px * px + py * py
                else:
                    p2 = px * px + py * py
                    lo = p2 if p2 < lo else lo
                    hi = p2 if p2 > hi else hi
            self._spread = keep * self._spread + (hi - lo)
            self._n += 1
            self._thrust.update(accel_z_m_s2, self._alpha, keep, self._lp_z)
            warm = self._n * h >= WARMUP_S
            if warm and self._spread > EVIDENCE * min(score):
                best = min(range(len(score)), key=score.__getitem__)
                cur = self.choice
                if best != cur and score[best] < SWITCH_MARGIN * score[cur]:
                    self.choice = best
                    changed = True
            elif warm:
                best = self._thrust.choose(self.choice, keep)
                if best != self.choice:
                    self.choice = best
                    changed = True
        self._y2, self._y1 = y1, y
        return changed


RPM_FIT_MEMORY_S = 0.5  # the rotor-speed fit's averaging time
RPM_FIT_STEP_MAX = 0.1  # speed-fraction gap between command and rotor above which a step may be torque-limited
RPM_FIT_CHANGE = 0.05  # the fitted lag replaces the model's once it differs by this fraction
RPM_FIT_EXCITATION = 1e-3  # least unexplained speed spread (fractions^2, summed over the fit's memory)
RPM_FIT_TAU_S = (0.005, 0.15)  # a fitted lag outside this is not a hobby rotor's: ignored
RPM_FIT_EVERY = 8  # one step in this many enters the fit: a lag moves over seconds, and the fit costs
# as much as a quarter of a control step


class RotorLagFit:
    """The rotor lag from ESC telemetry: a least-squares fit of the exact first-order step to the reports.

    A rotor told u from speed r (fractions of the top speed) is at r + alpha (s u - r) one step later, alpha =
    1 - exp(-dt / tau) and s the supply's scale on the top speed (the pack's voltage against nominal). The
    fit is linear in (a, b) = (alpha s, alpha): dr = a u - b r, pooled over the four rotors with forgetting.
    Steps whose command is more than RPM_FIT_STEP_MAX from the rotor are left out: the motor's torque may
    have limited them, which is not lag.
    """

    __slots__ = ("_cmds", "_prev", "_s", "_keep", "_dt_s", "tau_s", "_k", "due")

    def __init__(self, delay_steps: int) -> None:
        self._cmds: deque[tuple[float, float, float, float]] = deque([(0.0, 0.0, 0.0, 0.0)] * (delay_steps + 1),
                                                                     maxlen=delay_steps + 1)
        self._prev: tuple[float, float, float, float] | None = None
        self._s = [0.0] * 5  # sum u^2, u r, r^2, u dr, r dr
        self._keep = 0.0
        self._dt_s = -1.0
        self.tau_s: float | None = None  # None until the fit is determined
        self._k = 0  # steps since the last pair was fitted
        # The flight core takes every other report (FlightCore.step skips the others); a pair is two consecutive
        # ones, so when ``due`` it hands the report it skips to ``stash`` and the next to ``update``.
        self.due = False

    def restart_block(self) -> None:
        """The next pair is RPM_FIT_EVERY steps on (arming: the pairs' phase does not depend on the samples
        before); what was fitted is kept."""
        self._k, self.due, self._prev = 0, False, None

    def push_command(self, cmd: tuple[float, float, float, float]) -> None:
        """The command sent this step (after the report of this step was used)."""
        self._cmds.append(cmd)  # (bounded: the oldest drops out)

    def stash(self, report_rad_s: tuple[float, float, float, float], speed_max_rad_s: float) -> None:
        """The report before the next ``update``'s (rad/s, as fractions of ``speed_max_rad_s``): the pair's first."""
        k = 1.0 / speed_max_rad_s if speed_max_rad_s > 0.0 else 0.0
        r1, r2, r3, r4 = report_rad_s
        if math.isfinite(r1 + r2 + r3 + r4):
            self._prev = (r1 * k, r2 * k, r3 * k, r4 * k)

    def update(self, report: tuple[float, float, float, float], dt_s: float) -> float | None:
        """Every other report (speed fractions, ``delay_steps`` old); the fitted lag, or None while undetermined.
        A pair enters the fit once in RPM_FIT_EVERY steps."""
        prev = self._prev
        if prev is None:
            self._k += 2
            if self._k + 2 >= RPM_FIT_EVERY:
                self.due = True
            return self.tau_s
        self._prev = None
        self.due = False
        self._k = 0
        if dt_s != self._dt_s:
            self._keep = math.exp(-dt_s * RPM_FIT_EVERY / RPM_FIT_MEMORY_S)
            self._dt_s = dt_s
        u4 = self._cmds[0]  # the command that moved the rotors from ``prev`` to ``report``
        s = self._s
        k = self._keep
        suu, sur, srr, sud, srd = s[0] * k, s[1] * k, s[2] * k, s[3] * k, s[4] * k
        lim = RPM_FIT_STEP_MAX
        # Per rotor, written out (a zip loop cost twice the arithmetic); unchained compares, which CPython 3.11
        # specialises. A rotor enters when its command is near its speed and inside (0, 1).
        u, r, n = u4[0], prev[0], report[0]
        e = u - r
        if -lim < e and e < lim and 0.0 < u and u < 1.0:
            d = n - r
            suu, sur, srr, sud, srd = suu + u * u, sur + u * r, srr + r * r, sud + u * d, srd + r * d
        u, r, n = u4[1], prev[1], report[1]
        e = u - r
        if -lim < e and e < lim and 0.0 < u and u < 1.0:
            d = n - r
            suu, sur, srr, sud, srd = suu + u * u, sur + u * r, srr + r * r, sud + u * d, srd + r * d
        u, r, n = u4[2], prev[2], report[2]
        e = u - r
        if -lim < e and e < lim and 0.0 < u and u < 1.0:
            d = n - r
            suu, sur, srr, sud, srd = suu + u * u, sur + u * r, srr + r * r, sud + u * d, srd + r * d
        u, r, n = u4[3], prev[3], report[3]
        e = u - r
        if -lim < e and e < lim and 0.0 < u and u < 1.0:
            d = n - r
            suu, sur, srr, sud, srd = suu + u * u, sur + u * r, srr + r * r, sud + u * d, srd + r * d
        s[0], s[1], s[2], s[3], s[4] = suu, sur, srr, sud, srd
        # Normal equations of dr = a u - b r: [suu -sur; -sur srr] (a, b) = (sud, -srd).
        det = suu * srr - sur * sur
        # Only an excited fit counts: det / suu is the spread of the rotors' speeds that their commands do
        # not explain, what b is read from. In a steady hover it is the reports' quantisation, and b from
        # it anything (a 180 s lag once: the lead then drove the commands bang-bang).
        if suu > 0.0 and det > RPM_FIT_EXCITATION * suu:
            b = (suu * -srd + sur * sud) / det
            if 0.0 < b < 1.0:
                tau = -dt_s / math.log(1.0 - b)
                if RPM_FIT_TAU_S[0] <= tau <= RPM_FIT_TAU_S[1]:
                    self.tau_s = tau
        return self.tau_s
