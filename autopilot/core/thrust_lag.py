"""The rotor lag read off the collective thrust: the accelerometer's z against the motor commands sent.

Not in the paper; the second channel of autopilot/core/lag_estimator.py's
multiple-model estimate. Roll and pitch torque hardly move in a hover, so
that channel has no evidence until a flip's rotation has begun, too late for
it (a 50 ms rotor flown as 25 ms: RMS 0.89 rad/s against 0.24 told). The climb
before a flip steps the collective by about the hover thrust, and the
accelerometer sees the thrust directly: -T/m along body z.

For each candidate time constant tau_i each rotor's speed fraction follows
the commands sent through a first-order lag, r <- r + alpha_i (u - r), and
the candidate's thrust is sum r^2 (a scale the fit finds: mass and thrust
coefficient need not be known). The accelerometer's z and each candidate go
through the gyro's low-pass (the same timing, and the rotor vibration
filtered out), and their first differences d_a and d_i (free of the slowly
moving drag, tilt and bias) are compared by least squares with forgetting:

    R_i = S_aa - S_ai^2 / S_ii,    S_xy = sum keep^k x y

R_i is what candidate i leaves unexplained. A candidate takes over when the
collective has moved (S_ii of the chosen one above ``EXCITATION``), it leaves
less than ``SWITCH_MARGIN`` times the chosen one's, and the gap is more than
``EVIDENCE`` times the best one's miss per sample (R_best (1 - keep)).

Timing: the sample that closes step k is compared with the rotors as the
commands up to step k - 1 left them, one step older than the causal match.
Flown on the realistic vehicle (climb of the paper's flip, plant lag 15-50 ms)
the causal match reads 10-15 ms long (the pack sags as the rotors spin up, the
IMU chip filters); this one reads 15 -> 25 (the motor's torque limits the
spin-up), 25 -> 30, 35 -> 40, 50 -> 50 ms, and ADRC flies a lag told up to
15 ms long as well as the right one.
"""

from __future__ import annotations

import math

CUTOFF_HZ = 10.0  # the accelerometer's and the candidates' low-pass: a lag's step answer lies below it, noise not
EXCITATION = 0.005  # sum of squared differences of sum r^2 (fractions^2): a hover's is ~5e-4, a climb's ~0.05
EVIDENCE = 20.0
SWITCH_MARGIN = 0.9
DIFFERENTIAL_MAX = 0.3  # command spread (max - min, fractions) above which a sample is not collective

Quad = tuple[float, float, float, float]


class ThrustLagScore:
    """Each candidate's unexplained accelerometer z, from the motor commands and the specific force."""

    __slots__ = ("_n", "_r", "_f", "_a", "_saa", "_sai", "_sii", "_cmd")

    def __init__(self, n_candidates: int) -> None:
        self._n = n_candidates
        self.reset()

    def reset(self) -> None:
        n = self._n
        self._r: list[float] | None = None  # 4 rotor fractions per candidate, None before the first command
        self._f = [0.0] * (4 * n)  # per candidate its filtered thrust's x[n-1], x[n-2], y[n-1], y[n-2]
        self._a = (0.0, 0.0, 0.0, 0.0)  # the same for the accelerometer z
        self._saa = 0.0
        self._sai = [0.0] * n
        self._sii = [0.0] * n
        self._cmd: Quad | None = None

    def push_motors(self, cmd: Quad) -> None:
        """The motor commands sent this step."""
        self._cmd = cmd

    def update(self, accel_z_m_s2: float, alpha: list[float], keep: float,
               lowpass: tuple[float, float, float, float, float]) -> None:
        """One sample's specific force along body z; ``alpha`` each candidate's lag factor for this step."""
        u = self._cmd
        if u is None or not math.isfinite(accel_z_m_s2):
            return
        b0, b1, b2, a1, a2 = lowpass  # direct form I, as the gyro's
        r, f = self._r, self._f
        u1, u2, u3, u4 = u
        if r is None:  # at rest on the first commands: every candidate agrees
            r = self._r = [u1, u2, u3, u4] * self._n
            t0 = u1 * u1 + u2 * u2 + u3 * u3 + u4 * u4
            f[:] = [t0] * len(f)
            self._a = (accel_z_m_s2,) * 4
        ax1, ax2, ay1, ay2 = self._a
        ya = b0 * accel_z_m_s2 + b1 * ax1 + b2 * ax2 - a1 * ay1 - a2 * ay2
        self._a = (accel_z_m_s2, ax1, ya, ay1)
        da = ya - ay1
        # Only a collective move is evidence: while the rotors are told apart (a flip's torque) they meet
        # their torque limits and the pack's sag unevenly, which sum r^2 through one lag does not describe.
        lo, hi = min(u), max(u)
        fit = hi - lo < DIFFERENTIAL_MAX
        if fit:
            self._saa = keep * self._saa + da * da
        sai, sii = self._sai, self._sii
        for i, al in enumerate(alpha):
            j = 4 * i
            r1, r2, r3, r4 = r[j], r[j + 1], r[j + 2], r[j + 3]
            t = r1 * r1 + r2 * r2 + r3 * r3 + r4 * r4  # the rotors as the commands before ``u`` left them
            r[j], r[j + 1], r[j + 2], r[j + 3] = r1 + al * (u1 - r1), r2 + al * (u2 - r2), r3 + al * (u3 - r3), \
                r4 + al * (u4 - r4)
            x1, x2, y1, y2 = f[j], f[j + 1], f[j + 2], f[j + 3]
            y = b0 * t + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2
            f[j], f[j + 1], f[j + 2], f[j + 3] = t, x1, y, y1
            if fit:
                di = y - y1
                sai[i] = keep * sai[i] + da * di
                sii[i] = keep * sii[i] + di * di

    def choose(self, current: int, keep: float) -> int:
        """The candidate the evidence picks over ``current`` (``current`` itself without enough evidence)."""
        sii = self._sii
        if sii[current] <= EXCITATION:
            return current
        saa, sai = self._saa, self._sai
        miss = [saa - (sai[i] * sai[i] / sii[i] if sii[i] > 0.0 else 0.0) for i in range(self._n)]
        best = min(range(self._n), key=miss.__getitem__)
        m_best, m_cur = miss[best], miss[current]
        if best != current and m_best < SWITCH_MARGIN * m_cur and m_cur - m_best > EVIDENCE * m_best * (1.0 - keep):
            return best
        return current
