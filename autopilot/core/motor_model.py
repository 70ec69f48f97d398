"""The controller's model of the rotors: first-order speed lag, command delay, optional lag compensation.

One model (paper-notes "ESO": feed the observer the torque the rotors really produce, or the lag is read as
disturbance):
1. Predict the torque the rotors deliver over each coming control interval, from the commanded speeds through a
   first-order lag (time constant tau_m, the exact discrete step alpha = 1 - exp(-dt/tau_m)) and a pure delay of
   whole samples, and hand that to the ESO.
2. Optionally lead the command so the modelled rotors reach the allocator's target with a faster effective time
   constant ``lead_tau_s`` (0 = in one step, >= tau_m = no lead): u = m + (alpha_e / alpha) (target - m), clipped to
   [0, 1], its gain at most ``lead_gain_max``. This is not in the paper; without it a 25 ms lag costs ~w_d_dot *
   tau_m = 3 rad/s of rate error at every corner of a flip's ramps.
Speeds: fractions of the top speed (the wire's unit); thrust T_max m^2; the model takes the clipped command.
3. Say how fast the yaw share may move (``yaw_share_alpha``). A rotor's yaw torque is its drag k_m T plus the
   reaction J_r dOmega/dt of spinning it up, the larger part of any change faster than ~7 rad/s at hover: a yaw share
   moving the drag torque by d(tau) delivers (1 + T_r s) d(tau), T_r = J_r Omega_max sum(1/m_i) / (8 k_m T_max),
   0.14 s at hover. Through the motor lag only, the yaw loop ran at 5.6x its design gain above ~40 rad/s and one step of
   unmodelled delay left a ~60 Hz limit cycle; the share goes through 1 / (1 + k T_r s) (k = ``yaw_filter_scale``,
   2), so the yaw rate loop runs at half the roll/pitch bandwidth, as PX4's defaults do.
3b. Rotors without inertia (RotorPy's, SIH's) yaw by drag alone through the lag, which nothing cancels: a tau_m
    filter made a 4.4 Hz limit cycle (hover std 0.34 at 50 ms). Half bandwidth as a gain, ``yaw_gain`` 1 / k, and a
    10 ms low-pass against the noise the yaw split amplifies (1 / (4 k_m)): std 0.004-0.010 at 5-80 ms.
4. Never ask for more than the motors can give (``motor_torque_max_nm``, Kt (I_max - I0) from the vehicle file): per
   step a rotor's speed moves at most (Q_max - k_drag Omega^2) dt / J_r up and (Q_max + k_drag Omega^2) dt / J_r down
   with a braking ESC (k_drag Omega^2 dt / J_r coasting). The model's step is clipped there and so is the led command
   (u at that reach, not 0 or 1), and the allocator plans within it.
5. Follow the measured rotors (``observe``): each ESC report, ``rpm_delay_steps`` old, moves the model's speeds by
   its miss of what the model said for that time, so a wrong lag or limit costs one step, not a drift (the flight
   core also fits the lag to the reports, autopilot/core/lag_estimator.py).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

Quad = tuple[float, float, float, float]
# Below this speed fraction T_r's linearisation (dm = dT / (2 T_max m)) is not used: a stopped rotor would
# freeze the yaw share for good. 0.1 = 1 % of the rotor's thrust.
_YAW_SPEED_FLOOR = 0.1
_DRAG_YAW_TAU_S = 0.01  # rotors without reaction torque: the yaw share's low-pass (item 3b)
YAW_ALPHA_EVERY = 4  # the yaw share's factor follows the speeds once in this many steps (T_r >= 0.14 s; 5 divisions)


@dataclass(frozen=True, slots=True)
class MotorModelConfig:
    tau_s: float  # modelled rotor time constant; 0 = instant
    delay_steps: int  # command reaches the rotors this many samples late
    lead_tau_s: float | None  # effective time constant after compensation; None = no lead
    rotor_inertia_kg_m2: float  # J_r: accelerating a rotor yaws the body (reaction torque); 0 = no reaction
    rotor_speed_max_rad_s: float
    torque_coef_m: float  # k_m, drag torque per thrust; 0 = the yaw share is not slowed for the reaction
    yaw_filter_scale: float  # k: the yaw share's time constant is k T_r (see the module docstring)
    # The motors' torque limit (item 4): Q_max = Kt (I_max - I0); 0 = none (the idealised rotor).
    motor_torque_max_nm: float = 0.0
    drag_torque_coef: float = 0.0  # k_m k_f: a rotor's drag torque is this x Omega^2 (N m s^2)
    esc_brake: bool = True  # the ESC may pull a rotor down at -Q_max (else it coasts on its drag)
    rpm_delay_steps: int = 1  # a rotor-speed report describes the rotors this many samples back (item 5)
    estimate_lag: bool = True  # tau_s 0: the flight core estimates the lag in flight (lag_estimator.py)
    lead_gain_max: float = 0.0  # the lead multiplies a command change at most this much; 0: no bound


class MotorModel:
    """Rotors 1..4 in the layout's canonical order: 1 and 2 counter-clockwise, 3 and 4 clockwise
    (autopilot/core/rotor_layout.py; the flight core maps output indices to it)."""

    __slots__ = ("cfg", "_speed", "_queue", "_dt_s", "_alpha", "_lead_gain", "_thrust_max_n",
                 "_static_bounds", "_deadbeat", "_react_k", "_yaw_k", "_yaw_tau_min_s", "_limited", "_up",
                 "_down", "_drag", "_history", "yaw_gain", "_k3", "_inv_speed_max", "_yaw_alpha", "_yaw_n")

    def __init__(self, cfg: MotorModelConfig, thrust_max_n: float) -> None:
        self.cfg = cfg
        self._thrust_max_n = thrust_max_n
        self._k3 = thrust_max_n / 3.0  # the mean thrust's factor (command)
        self._inv_speed_max = 1.0 / cfg.rotor_speed_max_rad_s if cfg.rotor_speed_max_rad_s > 0.0 else 0.0
        self._speed: Quad = (0.0, 0.0, 0.0, 0.0)
        self._queue: deque[tuple[Quad, float]] = deque()
        self._dt_s = -1.0
        self._alpha = 1.0
        self._lead_gain = 1.0
        t = thrust_max_n
        self._static_bounds = ((0.0, 0.0, 0.0, 0.0), (t, t, t, t))
        self._deadbeat = self._limited = False
        self._react_k = self._yaw_k = self._yaw_tau_min_s = self._up = self._down = self._drag = 0.0
        self.yaw_gain = 1.0  # what the yaw share takes of the law's yaw torque (item 3b)
        self._history: deque[Quad] = deque()
        self._yaw_alpha, self._yaw_n = 1.0, YAW_ALPHA_EVERY  # the last factor, and steps since (due now)
        self.reset((0.0, 0.0, 0.0, 0.0))

    def set_config(self, cfg: MotorModelConfig) -> None:
        self._inv_speed_max = 1.0 / cfg.rotor_speed_max_rad_s if cfg.rotor_speed_max_rad_s > 0.0 else 0.0
        if cfg.delay_steps != self.cfg.delay_steps or cfg.rpm_delay_steps != self.cfg.rpm_delay_steps:
            self.cfg = cfg
            self.reset(self._speed)
        self.cfg = cfg
        self._dt_s = -1.0
        self._yaw_n = YAW_ALPHA_EVERY

    def reset(self, speed_frac: Quad) -> None:
        """Start from rotors at ``speed_frac`` (e.g. hover when armed in the air)."""
        self._speed = speed_frac
        self._yaw_n = YAW_ALPHA_EVERY
        self._history = deque([speed_frac] * self.cfg.rpm_delay_steps)
        t = self._thrust_max_n  # rotors held at speed_frac: T_max m^2 each
        thrusts: Quad = (t * speed_frac[0] ** 2, t * speed_frac[1] ** 2, t * speed_frac[2] ** 2, t * speed_frac[3] ** 2)
        self._queue = deque([(thrusts, 0.0)] * self.cfg.delay_steps)

    def _retune(self, dt_s: float) -> None:
        tau = self.cfg.tau_s
        self._alpha = 1.0 if tau <= 0.0 else 1.0 - math.exp(-dt_s / tau)
        lead = self.cfg.lead_tau_s
        if lead is None or tau <= 0.0 or lead >= tau:
            self._lead_gain = 1.0
        else:
            alpha_e = 1.0 if lead <= 0.0 else 1.0 - math.exp(-dt_s / lead)
            self._lead_gain = alpha_e / self._alpha
        # MOT_LEAD_GMAX: past a gain of ~3 the hover's noise drives a limit cycle (tests/test_motor_lead_chatter.py).
        bounded = 0.0 < self.cfg.lead_gain_max < self._lead_gain
        self._lead_gain = self.cfg.lead_gain_max if bounded else self._lead_gain
        # Only a one-step (deadbeat) lead lands exactly where the allocator plans.
        self._deadbeat = self._lead_gain != 1.0 and lead == 0.0 and not bounded
        # Reaction torque per unit of speed-fraction change over one step (N m).
        self._react_k = self.cfg.rotor_inertia_kg_m2 * self.cfg.rotor_speed_max_rad_s / dt_s
        # yaw_share_alpha: k T_r = _yaw_k sum(1/m_i), at least tau_m when led; nothing for instant rotors.
        c = self.cfg
        reacting = tau > 0.0 and c.torque_coef_m > 0.0 and c.rotor_inertia_kg_m2 > 0.0
        self._yaw_k = (c.yaw_filter_scale * c.rotor_inertia_kg_m2 * c.rotor_speed_max_rad_s
                       / (8.0 * c.torque_coef_m * self._thrust_max_n)) if reacting else 0.0
        drag_only = not reacting and tau > 0.0 and c.yaw_filter_scale > 0.0  # item 3b
        self.yaw_gain = 1.0 / c.yaw_filter_scale if drag_only else 1.0
        self._yaw_tau_min_s = _DRAG_YAW_TAU_S if drag_only else (tau if reacting and self._lead_gain != 1.0 else 0.0)
        # Per-step speed-fraction reach at the torque limit (item 4), Euler at the step's start speed:
        # up to + _up - _drag m^2, down to - _down - _drag m^2.
        q_max, jr, w_max = c.motor_torque_max_nm, c.rotor_inertia_kg_m2, c.rotor_speed_max_rad_s
        self._limited = q_max > 0.0 and jr > 0.0 and w_max > 0.0
        if self._limited:
            self._up = q_max * dt_s / (jr * w_max)
            self._down = self._up if c.esc_brake else 0.0
            self._drag = c.drag_torque_coef * w_max * dt_s / jr
        self._dt_s = dt_s

    def plan(self, dt_s: float, lead: bool = True) -> tuple[tuple[Quad, Quad], float]:
        """What the allocator may plan with over the next interval: ((lo, hi), the yaw share's factor)."""
        if abs(dt_s - self._dt_s) > 1e-12:
            self._retune(dt_s)
        m1, m2, m3, m4 = self._speed
        n = self._yaw_n + 1
        if n < YAW_ALPHA_EVERY:
            self._yaw_n = n
            yaw_alpha = self._yaw_alpha
        else:
            self._yaw_n = 0
            tr = 0.0
            k = self._yaw_k
            if k > 0.0:
                f = _YAW_SPEED_FLOOR
                tr = k * (1.0 / (m1 if m1 > f else f) + 1.0 / (m2 if m2 > f else f) + 1.0 / (m3 if m3 > f else f)
                          + 1.0 / (m4 if m4 > f else f))
            tr = tr if tr > self._yaw_tau_min_s else self._yaw_tau_min_s
            yaw_alpha = self._yaw_alpha = 1.0 - math.exp(-dt_s / tr) if tr > 0.0 else 1.0
        # Only a one-step (deadbeat) lead lands exactly where the allocator plans; a partial lead or none: static.
        if not (self._deadbeat and lead):
            return self._static_bounds, yaw_alpha
        t = self._thrust_max_n
        a = self._alpha
        b = 1.0 - a
        if self._limited:
            lo1, hi1 = self._reach(m1, a, b)
            lo2, hi2 = self._reach(m2, a, b)
            lo3, hi3 = self._reach(m3, a, b)
            lo4, hi4 = self._reach(m4, a, b)
            return ((t * (lo1 * lo1), t * (lo2 * lo2), t * (lo3 * lo3), t * (lo4 * lo4)),
                    (t * (hi1 * hi1), t * (hi2 * hi2), t * (hi3 * hi3), t * (hi4 * hi4))), yaw_alpha
        m1, m2, m3, m4 = m1 * b, m2 * b, m3 * b, m4 * b
        lo = (t * (m1 * m1), t * (m2 * m2), t * (m3 * m3), t * (m4 * m4))
        m1, m2, m3, m4 = m1 + a, m2 + a, m3 + a, m4 + a
        return (lo, (t * (m1 * m1), t * (m2 * m2), t * (m3 * m3), t * (m4 * m4))), yaw_alpha

    def _reach(self, m: float, a: float, b: float) -> tuple[float, float]:
        """One rotor's reachable speed fractions at the step's end: the lag's within the torque limit's."""
        d = self._drag * m * m
        lo, hi = m * b, m * b + a
        lo_t, hi_t = m - self._down - d, m + self._up - d
        return (lo if lo > lo_t else lo_t), (hi if hi < hi_t else hi_t)

    def observe_rad_s(self, speed_rad_s: Quad) -> Quad | None:
        """``observe`` in rad/s; returns the speed fractions it took (None: a report that is not four finite
        speeds, ignored)."""
        r1, r2, r3, r4 = speed_rad_s
        if not math.isfinite(r1 + r2 + r3 + r4):
            return None
        k = self._inv_speed_max
        r1, r2, r3, r4 = frac = (r1 * k, r2 * k, r3 * k, r4 * k)
        h = self._history
        if len(h) == 1:  # the usual one-sample-old report, ``observe`` written out (every step)
            o1, o2, o3, o4 = h[0]
            s1, s2, s3, s4 = self._speed
            self._speed = (s1 + (r1 - o1), s2 + (r2 - o2), s3 + (r3 - o3), s4 + (r4 - o4))
        else:
            self.observe(frac)
        return frac

    def observe(self, speed_frac: Quad) -> None:
        """ESC-reported speeds, ``rpm_delay_steps`` old (item 5): the model moves by their miss of its own."""
        h = self._history
        if h:
            o1, o2, o3, o4 = h[0]
            r1, r2, r3, r4 = speed_frac
            s1, s2, s3, s4 = self._speed
            d1, d2, d3, d4 = r1 - o1, r2 - o2, r3 - o3, r4 - o4
            self._speed = (s1 + d1, s2 + d2, s3 + d3, s4 + d4)
            if len(h) > 1:
                # The later entries move by the same amount: a later report corrects only what this one did
                # not. (With one entry, the usual one-sample-old report, it is dropped at the next command.)
                self._history = deque((p1 + d1, p2 + d2, p3 + d3, p4 + d4) for p1, p2, p3, p4 in h)
        else:
            self._speed = speed_frac

    def yaw_share_alpha(self, dt_s: float) -> float:
        """The yaw share low-pass's per-step factor (1 = none): item 3's k T_r, at least tau_m when led."""
        return self.plan(dt_s)[1]

    def reachable_thrust_n(self, dt_s: float, lead: bool = True) -> tuple[Quad, Quad]:
        """Per-rotor thrust range reachable by the next interval's end (the allocator plans within it)."""
        return self.plan(dt_s, lead)[0]

    def command(self, target_frac: Quad, dt_s: float, lead: bool = True) -> tuple[Quad, Quad, float]:
        """Motor command to send, and over the interval the rotors act next: their mean
        thrusts (N) and the yaw reaction torque of their acceleration (N m, body z)."""
        if abs(dt_s - self._dt_s) > 1e-12:
            self._retune(dt_s)
        m1, m2, m3, m4 = self._speed
        u1, u2, u3, u4 = target_frac
        g = self._lead_gain if lead else 1.0
        if g != 1.0:
            u1, u2, u3, u4 = m1 + g * (u1 - m1), m2 + g * (u2 - m2), m3 + g * (u3 - m3), m4 + g * (u4 - m4)
            u1 = 0.0 if u1 < 0.0 else (1.0 if u1 > 1.0 else u1)
            u2 = 0.0 if u2 < 0.0 else (1.0 if u2 > 1.0 else u2)
            u3 = 0.0 if u3 < 0.0 else (1.0 if u3 > 1.0 else u3)
            u4 = 0.0 if u4 < 0.0 else (1.0 if u4 > 1.0 else u4)
        a = self._alpha
        n1, n2, n3, n4 = m1 + a * (u1 - m1), m2 + a * (u2 - m2), m3 + a * (u3 - m3), m4 + a * (u4 - m4)
        if self._limited:
            # Never ask for more than the motor's torque gives: a command past the limit moves the rotor
            # no faster, and only the lag's own command keeps the model and the rotor together.
            # (Per rotor, written out: four method calls cost more than the arithmetic.)
            up, dn, dr = self._up, self._down, self._drag
            d = dr * m1 * m1
            if n1 > m1 + up - d:
                n1 = m1 + up - d
                u1 = m1 + (n1 - m1) / a
            elif n1 < m1 - dn - d:
                n1 = m1 - dn - d
                u1 = m1 + (n1 - m1) / a
            d = dr * m2 * m2
            if n2 > m2 + up - d:
                n2 = m2 + up - d
                u2 = m2 + (n2 - m2) / a
            elif n2 < m2 - dn - d:
                n2 = m2 - dn - d
                u2 = m2 + (n2 - m2) / a
            d = dr * m3 * m3
            if n3 > m3 + up - d:
                n3 = m3 + up - d
                u3 = m3 + (n3 - m3) / a
            elif n3 < m3 - dn - d:
                n3 = m3 - dn - d
                u3 = m3 + (n3 - m3) / a
            d = dr * m4 * m4
            if n4 > m4 + up - d:
                n4 = m4 + up - d
                u4 = m4 + (n4 - m4) / a
            elif n4 < m4 - dn - d:
                n4 = m4 - dn - d
                u4 = m4 + (n4 - m4) / a
        h = self._history
        if h:
            h.append((m1, m2, m3, m4))
            h.popleft()
        self._speed = (n1, n2, n3, n4)
        t = self._thrust_max_n
        tau = self.cfg.tau_s
        if tau <= 0.0:
            # Instant rotors jump to the command; there is no spin-up reaction.
            thrusts = (t * n1 * n1, t * n2 * n2, t * n3 * n3, t * n4 * n4)
            react = 0.0
        else:
            # Lagging rotors move through the interval: mean of T_max m^2 along the way.
            # (m^2 + m n + n^2) as m (m + n) + n^2: one product fewer.
            k3 = self._k3
            thrusts = (k3 * (m1 * (m1 + n1) + n1 * n1), k3 * (m2 * (m2 + n2) + n2 * n2),
                       k3 * (m3 * (m3 + n3) + n3 * n3), k3 * (m4 * (m4 + n4) + n4 * n4))
            # The motor torque that spins a rotor up reacts on the body, along its drag
            # torque's sign (+ for the CCW rotors 1 and 2, - for 3 and 4): J_r dOmega/dt,
            # the plant's largest yaw transient.
            react = self._react_k * (((n1 - m1) + (n2 - m2)) - ((n3 - m3) + (n4 - m4)))
        if self._queue:
            self._queue.append((thrusts, react))
            thrusts, react = self._queue.popleft()
        return (u1, u2, u3, u4), thrusts, react
