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
(``supplied_top_speed``).

Integration, exact where it can be. A step in which the torque the lag asks for stays within the limits
all the way (``begin`` says so: the asked torque is convex in Omega along the lag's path, so its ends
and its one interior minimum decide) is the idealised rotor's step, the very same code. Otherwise each
RK4 sub-step of each rotor (``rotor_substep``): the lag's exact exponential while it is within the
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
    (dOmega/dt, Q, within now, within all step). A step all four rotors keep within is the idealised one."""
    d, q, free = start(lim, o, g, it)
    return d, q, free, free and lag_within(lim, o - g, g, g * e_step, it)


def rotor_substep(lim: MotorLimits, c: float, g: float, q0: float, free: bool, e_half: float, e_full: float,
                  it: float, h: float) -> Substep:
    """One rotor over a sub-step of ``h`` toward the held target ``c``, from speed c + ``g`` where the motor
    gives torque ``q0``, within its limits if ``free``; ``e_half``, ``e_full``, ``it`` are
    rotors.lag_factors' (it = -1/tau_m). ``prepare(h)`` must have been called.

    Returns (g, Q, free, mean Q, Omega_mid, dOmega/dt_mid, Omega_end, dOmega/dt_end): the new deviation
    from the target, motor torque and freedom at the end, the Simpson mean of the torque, and the stage
    values the rigid body integrates with.
    """
    kd, jr = lim.k_drag, lim.j_r
    o0 = c + g
    if free:
        g1 = g * e_full
        if lag_within(lim, c, g, g1, it):  # the idealised rotor's exact exponential
            gm = g * e_half
            om, dm, o1, d1 = c + gm, gm * it, c + g1, g1 * it
            q1 = jr * d1 + kd * o1 * o1
            return g1, q1, True, (q0 + 4.0 * (jr * dm + kd * om * om) + q1) / 6.0, om, dm, o1, d1
        return _rk4(lim, c, o0, q0, h)  # reaching a limit mid-way: only a motor too weak to hold its top speed
    w = lim.w_inf
    if w == math.inf:  # no drag: constant acceleration (lim.flow, inlined: the hot path of a flip)
        om, o1 = lim.flow(o0, q0 >= lim.q_max, 0), lim.flow(o0, q0 >= lim.q_max, 1)
    elif q0 >= lim.q_max:
        t0, t1 = lim.up
        om, o1 = (o0 + w * t0) / (1.0 + o0 * t0 / w), (o0 + w * t1) / (1.0 + o0 * t1 / w)
    elif lim.brake:
        t0, t1 = lim.down
        om, o1 = (o0 - w * t0) / (1.0 + o0 * t0 / w), (o0 - w * t1) / (1.0 + o0 * t1 / w)
    else:
        t0, t1 = lim.down
        om, o1 = o0 / (1.0 + t0 * o0), o0 / (1.0 + t1 * o0)
    # Never past the target: the lag takes over before it (and an instant lag's rotor stops there).
    om, o1 = (min(om, c), min(o1, c)) if o0 < c else (max(om, c), max(o1, c))
    # accel(lim, c, om) and accel(lim, c, o1), inlined: this is the hot path of a flip at the limits.
    q_hi, q_lo, it_, ijr = lim.q_max, lim.q_min, lim.inv_tau, lim.inv_jr
    qd = kd * om * om
    dm = (c - om) * it_ if c != om else 0.0
    qm = jr * dm + qd
    if qm > q_hi:
        dm, qm = (q_hi - qd) * ijr, q_hi
    elif qm < q_lo:
        dm, qm = (q_lo - qd) * ijr, q_lo
    qd = kd * o1 * o1
    d1 = (c - o1) * it_ if c != o1 else 0.0
    q1 = jr * d1 + qd
    f1 = True
    if q1 > q_hi:
        d1, q1, f1 = (q_hi - qd) * ijr, q_hi, False
    elif q1 < q_lo:
        d1, q1, f1 = (q_lo - qd) * ijr, q_lo, False
    return o1 - c, q1, f1, (q0 + 4.0 * qm + q1) / 6.0, om, dm, o1, d1


def _rk4(lim: MotorLimits, c: float, o0: float, q0: float, h: float) -> Substep:
    """RK4 on the limited ODE over a sub-step, the general case ``rotor_substep`` leaves to it."""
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


def supplied_top_speed(lim: MotorLimits, e_v: float, r_ohm: float, alpha: float,
                       u: tuple[float, float, float, float], o: tuple[float, float, float, float]) -> float:
    """The top speed w (rotor speed at command 1) on a pack of open-circuit voltage ``e_v`` and resistance
    ``r_ohm``, rated at w = ``alpha`` V, while the rotors at speeds ``o`` start toward u_i w.

    The pack's current and its voltage are one algebraic loop, solved here at the step's start, not with
    the last step's current: that lag turns a stiff loop unstable (with 0.5 ohm on 4S the rotors alternate
    between two speeds from step to step). Rotor i's motor gives Q_i = J_r (u_i w - o_i)/tau_m + k_drag
    o_i^2 within its limits, the pack carries I = sum u_i (Q_i/Kt + I0), and w = alpha (E - R I): linear in w
    for the rotors within their limits, so it is solved in closed form, the rotors at a limit held there,
    until the set of limited rotors stops changing (a few passes at most). An instant lag's motor is at a
    limit unless its rotor is at the target already."""
    ikt, q_hi, q_lo, kd = lim.inv_kt, lim.q_max, lim.q_min, lim.k_drag
    jt = lim.j_r * lim.inv_tau  # torque per rad/s of (target - speed): inf for an instant lag
    u1, u2, u3, u4 = u
    o1, o2, o3, o4 = o
    if not lim.instant:  # first, all four within their limits (hover, small signals): one closed form
        a = (u1 * u1 + u2 * u2 + u3 * u3 + u4 * u4) * jt * ikt
        b = (lim.i0 * (u1 + u2 + u3 + u4) + ikt * (u1 * (kd * o1 - jt) * o1 + u2 * (kd * o2 - jt) * o2
                                                   + u3 * (kd * o3 - jt) * o3 + u4 * (kd * o4 - jt) * o4))
        w = alpha * (e_v - r_ohm * b) / (1.0 + alpha * r_ohm * a)
        if (q_lo <= kd * o1 * o1 + jt * (u1 * w - o1) <= q_hi and q_lo <= kd * o2 * o2 + jt * (u2 * w - o2) <= q_hi
                and q_lo <= kd * o3 * o3 + jt * (u3 * w - o3) <= q_hi
                and q_lo <= kd * o4 * o4 + jt * (u4 * w - o4) <= q_hi):
            return w if w > 0.0 else 0.0
    jf = 0.0 if lim.instant else jt  # ... as the linear solve sees a rotor within its limits
    at = [0, 0, 0, 0]  # each motor: 0 within its limits, 1 at Q_max, -1 at its lower limit
    w = 0.0
    for _ in range(5):
        a, b = 0.0, lim.i0 * (u[0] + u[1] + u[2] + u[3])
        for i in range(4):
            if at[i] == 0:
                a += u[i] * u[i] * jf * ikt
                b += u[i] * (kd * o[i] - jf) * o[i] * ikt
            else:
                b += u[i] * (q_hi if at[i] > 0 else q_lo) * ikt
        w = alpha * (e_v - r_ohm * b) / (1.0 + alpha * r_ohm * a)
        if w <= 0.0:
            return 0.0
        moved = False
        for i in range(4):
            x = u[i] * w - o[i]
            q = kd * o[i] * o[i] + (jt * x if x != 0.0 else 0.0)
            now = 1 if q > q_hi else (-1 if q < q_lo else 0)
            if now != at[i]:
                at[i], moved = now, True
        if not moved:
            break
    return w


def lag_duty_torque(lim: MotorLimits, u: tuple[float, float, float, float], o0: tuple[float, float, float, float],
                    o1: tuple[float, float, float, float], dt_s: float) -> float:
    """sum_i u_i (mean torque) over a step the lag had within the limits, from the rotor speeds at its two
    ends: J_r (Omega_1 - Omega_0) / dt + k_drag (Omega_0^2 + Omega_0 Omega_1 + Omega_1^2) / 3 (the mean of
    Omega^2 with Omega linear in t, as the controller's motor model takes it)."""
    jd, k3 = lim.j_r / dt_s, lim.k_drag / 3.0
    a1, a2, a3, a4 = o0
    b1, b2, b3, b4 = o1
    return (u[0] * (jd * (b1 - a1) + k3 * (a1 * (a1 + b1) + b1 * b1))
            + u[1] * (jd * (b2 - a2) + k3 * (a2 * (a2 + b2) + b2 * b2))
            + u[2] * (jd * (b3 - a3) + k3 * (a3 * (a3 + b3) + b3 * b3))
            + u[3] * (jd * (b4 - a4) + k3 * (a4 * (a4 + b4) + b4 * b4)))


def pack_current_a(lim: MotorLimits, torque_duty_sum: float, duty_sum: float) -> float:
    """The pack current of four motors: sum_i u_i (Q_i / Kt + I0), from sum_i u_i Q_i and sum_i u_i."""
    return torque_duty_sum * lim.inv_kt + lim.i0 * duty_sum
