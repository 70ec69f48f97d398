"""Motor and ESC of each rotor: the first-order lag, limited by the torque the motor can give.

A rotor of inertia J_r is spun by its motor's torque Q against the propeller's aerodynamic drag torque
Q_drag = k_m k_f Omega^2 (the drag torque the body feels, sitl/plant/rotors.py ``forcing``):

    J_r dOmega/dt = Q - Q_drag(Omega)

The ESC asks for the idealised rotor's response, dOmega/dt = (Omega_cmd - Omega) / tau_m, which needs
Q = J_r (Omega_cmd - Omega) / tau_m + Q_drag. The motor gives at most

    Q_max = Kt (I_max - I0),   Kt = 60 / (2 pi Kv) N m/A   (Kv in rpm/V; I0 the no-load current)

so spin-up is dOmega/dt = min((Omega_cmd - Omega)/tau_m, (Q_max - Q_drag)/J_r). Spin-down: without
braking the ESC cannot pull the rotor back (Q >= 0), the rotor coasts on its drag, dOmega/dt >=
-Q_drag/J_r; an ESC that brakes (``esc_brake``, BLHeli's damped light) may add up to its limit against
the spin, Q >= -Q_max. A small signal asks for less than either limit and keeps the lag exactly: the
plant then computes the very expressions of the idealised rotor (sitl/plant/dynamics.py), bit for bit.
Left out: the bearing and iron loss Kt I0 on a coasting rotor (~0.005 N m against ~0.04 N m of drag at
hover on a 2212-class motor), and the back-EMF limit on current at high speed (the battery's voltage
sets the top speed instead, sitl/plant/battery.py).

Each motor draws I = Q/Kt + I0 from its ESC, and the ESC draws its duty cycle's share of that from the
pack (power through a buck converter: I_pack = u I at duty u, the normalised command). Without that
share the 1 kg quadrotor would take its motors' 4 x 4.4 A from a 4S pack in hover; with it, 9 A
(147 W, against 91 W of shaft power Q Omega; tests/test_battery.py works it through).
The pack's sag and this current are one algebraic loop, solved at each step's start
(sitl/plant/supply.py).

Integration, exact where it can be. A step in which the torque the lag asks for stays within the limits
all the way (``begin`` says so: the asked torque is convex in Omega along the lag's path, so its ends
and its one interior minimum decide) is the idealised rotor's step, the very same code. Otherwise each
RK4 sub-step of each rotor (``rotor_path``): the lag's exact exponential while it is within the
limits; at a limit, the closed form of J_r dOmega/dt = Q_lim - k_drag Omega^2 (a Riccati equation whose
flow over a fixed time is a Moebius map of Omega: tanh for Q_max, tan for the brake, 1/(1 + b Omega t)
for the coast, their constants computed once per sub-step length), the switch back to the lag taken at
the sub-step's end (a 0.2 s spin-up from rest ends within 1e-4 rad/s of a 64 times finer one). With
tau_m 0 (a scenario's ``motor_lag: false``) the ESC asks for the command at once: the rotor then runs
at its torque limit until it reaches it, never past it, and holds it if the motor can.
"""

from __future__ import annotations

import math

from autopilot.core.vehicle import Vehicle

Substep = tuple[float, float, bool, float, float, float, float, float]


class MotorLimits:
    """What one rotor's motor and ESC can do, as plain floats (a MotorSpec with ``kv_rpm_v`` > 0), and the
    closed-form flows at a limit over the sub-step length last asked for (``prepare``)."""

    __slots__ = ("kt", "inv_kt", "i0", "q_max", "q_min", "brake", "k_drag", "j_r", "inv_jr", "inv_tau", "instant",
                 "o_star", "w_inf", "h", "up", "down")

    def __init__(self, vehicle: Vehicle) -> None:
        # Vehicle checks what this divides by: J_r > 0 and I_max > I0 (autopilot/core/vehicle.py).
        spec = vehicle.motor
        self.kt = 60.0 / (2.0 * math.pi * spec.kv_rpm_v)  # N m/A
        self.inv_kt = 1.0 / self.kt
        self.i0 = float(spec.no_load_current_a)
        self.q_max = self.kt * (spec.current_max_a - spec.no_load_current_a)
        self.brake = bool(spec.esc_brake)
        self.q_min = -self.q_max if self.brake else 0.0
        self.k_drag = vehicle.torque_coef_m * vehicle.thrust_coef_n_s2  # Q_drag = k_drag Omega^2
        self.j_r = float(vehicle.rotor_inertia_kg_m2)
        self.inv_jr = 1.0 / self.j_r
        tau = vehicle.motor_time_constant_s
        self.instant = not tau > 0.0  # the lag asks for the command at once: only the torque limits
        self.inv_tau = math.inf if self.instant else 1.0 / tau
        # The lag's asked torque J_r (c - Omega)/tau + k_drag Omega^2 is least at Omega* = J_r / (2 tau k_drag).
        self.o_star = math.inf if self.instant or self.k_drag <= 0.0 else 0.5 * self.j_r * self.inv_tau / self.k_drag
        self.w_inf = math.sqrt(self.q_max / self.k_drag) if self.k_drag > 0.0 else math.inf  # Q_max = Q_drag
        self.h = -1.0
        self.up = self.down = (0.0, 0.0)

    def prepare(self, h: float) -> None:
        """The flows' constants over h/2 and h: tanh(s t) up at Q_max, then tan(s t) braking or b t coasting
        (s = sqrt(Q_max k_drag) / J_r, b = k_drag / J_r); without drag, the accelerations Q / J_r times t."""
        self.h = h
        a, b = self.q_max * self.inv_jr, self.k_drag * self.inv_jr
        ts = (0.5 * h, h)
        if b > 0.0:
            s = math.sqrt(a * b)
            self.up = (math.tanh(s * ts[0]), math.tanh(s * ts[1]))
            self.down = (math.tan(s * ts[0]), math.tan(s * ts[1])) if self.brake else (b * ts[0], b * ts[1])
        else:
            self.up = self.down = (a * ts[0], a * ts[1])

    def flow(self, o: float, up: bool, i: int) -> float:
        """Omega after h/2 (``i`` 0) or h (1) at the limit, from ``o``: at Q_max if ``up``, else the lower."""
        w = self.w_inf
        if w == math.inf:  # no drag: constant acceleration
            return o + self.up[i] if up else (o - self.down[i] if self.brake else o)
        if up:
            t = self.up[i]
            return (o + w * t) / (1.0 + o * t / w)
        if self.brake:
            t = self.down[i]
            return (o - w * t) / (1.0 + o * t / w)
        return o / (1.0 + self.down[i] * o)


def limits_from(vehicle: Vehicle) -> MotorLimits | None:
    """The plant's motor limits, or None for ``kv_rpm_v`` 0: the idealised rotor (the lag only)."""
    return MotorLimits(vehicle) if vehicle.motor.kv_rpm_v > 0.0 else None


def accel(lim: MotorLimits, c: float, o: float) -> tuple[float, float, bool]:
    """(dOmega/dt, motor torque Q, within the limits) at speed ``o`` toward ``c``."""
    qd = lim.k_drag * o * o
    d = (c - o) * lim.inv_tau if c != o else 0.0  # (an instant lag: +-inf, then limited)
    q = lim.j_r * d + qd
    if q > lim.q_max:
        return (lim.q_max - qd) * lim.inv_jr, lim.q_max, False
    if q < lim.q_min:
        return (lim.q_min - qd) * lim.inv_jr, lim.q_min, False
    return d, q, True


def start(lim: MotorLimits, o: float, g: float, it: float) -> tuple[float, float, bool]:
    """(dOmega/dt, motor torque Q, within the limits) at speed ``o`` = command + ``g``; ``it`` = -1/tau_m.
    Within the limits the acceleration is the idealised rotor's own ``g * it``, bit for bit."""
    if lim.instant:
        return accel(lim, o - g, o)
    qd = lim.k_drag * o * o
    d = g * it
    q = lim.j_r * d + qd
    if q > lim.q_max:
        return (lim.q_max - qd) * lim.inv_jr, lim.q_max, False
    if q < lim.q_min:
        return (lim.q_min - qd) * lim.inv_jr, lim.q_min, False
    return d, q, True


def reaction_accel(lim: MotorLimits, o: tuple[float, float, float, float], c: tuple[float, float, float, float],
                   s: tuple[float, ...]) -> float:
    """sum_i s_i dOmega_i/dt at speeds ``o`` toward targets ``c`` (yaw signs ``s``): ``start``'s accelerations,
    unrolled (the total disturbance asks for it every step)."""
    if lim.instant:
        return (s[0] * accel(lim, c[0], o[0])[0] + s[1] * accel(lim, c[1], o[1])[0]
                + s[2] * accel(lim, c[2], o[2])[0] + s[3] * accel(lim, c[3], o[3])[0])
    kd, jr, ijr, q_hi, q_lo, it = lim.k_drag, lim.j_r, lim.inv_jr, lim.q_max, lim.q_min, -lim.inv_tau
    total = 0.0
    for oi, ci, si in zip(o, c, s):
        qd = kd * oi * oi
        d = (oi - ci) * it
        q = jr * d + qd
        if q > q_hi:
            d = (q_hi - qd) * ijr
        elif q < q_lo:
            d = (q_lo - qd) * ijr
        total += si * d
    return total


def lag_within(lim: MotorLimits, c: float, g0: float, g1: float, it: float) -> bool:
    """Whether the lag's path from c + ``g0`` to c + ``g1`` asks for no torque beyond the limits, given
    that its start does not: the asked torque is convex in Omega, so its end and its least value decide."""
    o1 = c + g1
    q1 = lim.j_r * (g1 * it) + lim.k_drag * o1 * o1
    if not lim.q_min <= q1 <= lim.q_max:
        return False
    o0, os = c + g0, lim.o_star
    if o0 < os < o1 or o1 < os < o0:
        return lim.j_r * (c - os) * lim.inv_tau + lim.k_drag * os * os >= lim.q_min
    return True


def begin(lim: MotorLimits, o: float, g: float, it: float, e_step: float) -> tuple[float, float, bool, bool]:
    """``start`` and whether the lag stays within the limits to the step's end (``e_step`` = e^(-dt/tau_m)):
    (dOmega/dt, Q, within now, within all step). A step all four rotors keep within is the idealised one.
    Every rotor asks this every step: the lagged case is ``start`` then ``lag_within``, inlined."""
    if lim.instant:
        d, q, free = start(lim, o, g, it)
        return d, q, free, free and lag_within(lim, o - g, g, g * e_step, it)
    kd, jr, q_hi, q_lo = lim.k_drag, lim.j_r, lim.q_max, lim.q_min
    qd = kd * o * o
    d = g * it
    q = jr * d + qd
    if q > q_hi:
        return (q_hi - qd) * lim.inv_jr, q_hi, False, False
    if q < q_lo:
        return (q_lo - qd) * lim.inv_jr, q_lo, False, False
    c = o - g
    g1 = g * e_step
    o1 = c + g1
    q1 = jr * (g1 * it) + kd * o1 * o1
    if not q_lo <= q1 <= q_hi:
        return d, q, True, False
    o0, os = c + g, lim.o_star  # (lag_within's start, as it rounds)
    if o0 < os < o1 or o1 < os < o0:
        return d, q, True, jr * (c - os) * lim.inv_tau + kd * os * os >= q_lo
    return d, q, True, True


def rotor_path(lim: MotorLimits, c: float, g: float, q: float, free: bool, e_half: float, e_full: float,
               it: float, h: float, n: int, whole: bool = False) -> tuple[float, float, list[float]]:
    """One rotor over a step of ``n`` sub-steps of ``h`` toward the held target ``c``, from speed c + ``g``
    where the motor gives torque ``q``, within its limits if ``free`` and all step if ``whole`` (``begin``'s
    two flags: a rotor within all step is the lag's exponential, unchecked); ``e_half``, ``e_full``,
    ``it`` are rotors.lag_factors' (it = -1/tau_m). ``prepare(h)`` must have been called. The rotor does
    not depend on the body, so a step computes its path first, in one call.

    Returns (g at the end, the sum of the sub-steps' Simpson-mean motor torques, the stage values
    [Omega_mid, dOmega/dt_mid, Omega_end, dOmega/dt_end] of each sub-step in order). In a sub-step: the
    lag's exact exponential while its torque stays within the limits; at a limit, the closed-form flow
    (never past the target), and the lag again from the sub-step's end if it asks for less there.
    """
    kd, jr, q_hi, q_lo, inv_tau, ijr = lim.k_drag, lim.j_r, lim.q_max, lim.q_min, lim.inv_tau, lim.inv_jr
    w, (u0, u1), (t0, t1), brake = lim.w_inf, lim.up, lim.down, lim.brake
    stages: list[float] = []
    total = 0.0
    for _ in range(n):
        o0 = c + g
        if free:
            g1 = g * e_full
            if whole or lag_within(lim, c, g, g1, it):  # the idealised rotor's exact exponential
                gm = g * e_half
                om, dm, o1, d1 = c + gm, gm * it, c + g1, g1 * it
                q1 = jr * d1 + kd * o1 * o1
                total += (q + 4.0 * (jr * dm + kd * om * om) + q1) / 6.0
                stages += (om, dm, o1, d1)
                g, q = g1, q1
                continue
            # Reaching a limit mid-way: only a motor too weak to hold its top speed.
            g, q, free, r, om, dm, o1, d1 = _rk4(lim, c, o0, q, h)
            total += r
            stages += (om, dm, o1, d1)
            continue
        if w == math.inf:  # no drag: constant acceleration
            om, o1 = lim.flow(o0, q >= q_hi, 0), lim.flow(o0, q >= q_hi, 1)
        elif q >= q_hi:
            om, o1 = (o0 + w * u0) / (1.0 + o0 * u0 / w), (o0 + w * u1) / (1.0 + o0 * u1 / w)
        elif brake:
            om, o1 = (o0 - w * t0) / (1.0 + o0 * t0 / w), (o0 - w * t1) / (1.0 + o0 * t1 / w)
        else:
            om, o1 = o0 / (1.0 + t0 * o0), o0 / (1.0 + t1 * o0)
        # Never past the target: the lag takes over before it (and an instant lag's rotor stops there).
        if o0 < c:
            om, o1 = (om if om < c else c), (o1 if o1 < c else c)
        else:
            om, o1 = (om if om > c else c), (o1 if o1 > c else c)
        # accel(lim, c, om) and accel(lim, c, o1), inlined: this is the hot path of a flip at the limits.
        qd = kd * om * om
        dm = (c - om) * inv_tau if c != om else 0.0
        qm = jr * dm + qd
        if qm > q_hi:
            dm, qm = (q_hi - qd) * ijr, q_hi
        elif qm < q_lo:
            dm, qm = (q_lo - qd) * ijr, q_lo
        qd = kd * o1 * o1
        d1 = (c - o1) * inv_tau if c != o1 else 0.0
        q1 = jr * d1 + qd
        free = True
        if q1 > q_hi:
            d1, q1, free = (q_hi - qd) * ijr, q_hi, False
        elif q1 < q_lo:
            d1, q1, free = (q_lo - qd) * ijr, q_lo, False
        total += (q + 4.0 * qm + q1) / 6.0
        stages += (om, dm, o1, d1)
        g, q = o1 - c, q1
    return g, total, stages


def _rk4(lim: MotorLimits, c: float, o0: float, q0: float, h: float) -> Substep:
    """RK4 on the limited ODE over a sub-step, the general case ``rotor_path`` leaves to it."""
    h2 = 0.5 * h
    k1 = accel(lim, c, o0)[0]
    oa = o0 + h2 * k1
    k2 = accel(lim, c, oa)[0]
    ob = o0 + h2 * k2
    k3 = accel(lim, c, ob)[0]
    k4 = accel(lim, c, o0 + h * k3)[0]
    o1 = o0 + h * (k1 + 2.0 * (k2 + k3) + k4) / 6.0
    om = 0.5 * (oa + ob)
    dm, qm, _ = accel(lim, c, om)
    d1, q1, f1 = accel(lim, c, o1)
    return o1 - c, q1, f1, (q0 + 4.0 * qm + q1) / 6.0, om, dm, o1, d1
