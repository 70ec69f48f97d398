"""The pack and the motors as one circuit: the top rotor speed a sagging pack leaves, and the pack current.

Each motor draws I = Q/Kt + I0 (sitl/plant/motor.py), its ESC that current's duty-cycle share from the
pack, and the pack's terminal voltage E - R I (sitl/plant/battery.py) sets the rotor speed at command 1.
The current and the voltage are one algebraic loop: ``supplied_top_speed`` solves it at each step's
start; ``lag_duty_torque`` and ``pack_current_a`` give the current the step then drew. Pure, plain floats.
"""

from __future__ import annotations

from sitl.plant.motor import MotorLimits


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
    # Each motor: 0 within its limits, 1 at Q_max, -1 at its lower limit; first as the all-free solve
    # above left them (it failed), so that the usual case, a flip's step at the limits, takes one pass.
    # Unrolled over the four rotors: this runs every step of a flip.
    s1 = s2 = s3 = s4 = 0
    if not lim.instant:
        q = kd * o1 * o1 + jt * (u1 * w - o1)
        s1 = 1 if q > q_hi else (-1 if q < q_lo else 0)
        q = kd * o2 * o2 + jt * (u2 * w - o2)
        s2 = 1 if q > q_hi else (-1 if q < q_lo else 0)
        q = kd * o3 * o3 + jt * (u3 * w - o3)
        s3 = 1 if q > q_hi else (-1 if q < q_lo else 0)
        q = kd * o4 * o4 + jt * (u4 * w - o4)
        s4 = 1 if q > q_hi else (-1 if q < q_lo else 0)
    w = 0.0
    for _ in range(5):
        a, b = 0.0, lim.i0 * (u1 + u2 + u3 + u4)
        if s1 == 0:
            a += u1 * u1 * jf * ikt
            b += u1 * (kd * o1 - jf) * o1 * ikt
        else:
            b += u1 * (q_hi if s1 > 0 else q_lo) * ikt
        if s2 == 0:
            a += u2 * u2 * jf * ikt
            b += u2 * (kd * o2 - jf) * o2 * ikt
        else:
            b += u2 * (q_hi if s2 > 0 else q_lo) * ikt
        if s3 == 0:
            a += u3 * u3 * jf * ikt
            b += u3 * (kd * o3 - jf) * o3 * ikt
        else:
            b += u3 * (q_hi if s3 > 0 else q_lo) * ikt
        if s4 == 0:
            a += u4 * u4 * jf * ikt
            b += u4 * (kd * o4 - jf) * o4 * ikt
        else:
            b += u4 * (q_hi if s4 > 0 else q_lo) * ikt
        w = alpha * (e_v - r_ohm * b) / (1.0 + alpha * r_ohm * a)
        if w <= 0.0:
            return 0.0
        x = u1 * w - o1
        q = kd * o1 * o1 + (jt * x if x != 0.0 else 0.0)
        n1 = 1 if q > q_hi else (-1 if q < q_lo else 0)
        x = u2 * w - o2
        q = kd * o2 * o2 + (jt * x if x != 0.0 else 0.0)
        n2 = 1 if q > q_hi else (-1 if q < q_lo else 0)
        x = u3 * w - o3
        q = kd * o3 * o3 + (jt * x if x != 0.0 else 0.0)
        n3 = 1 if q > q_hi else (-1 if q < q_lo else 0)
        x = u4 * w - o4
        q = kd * o4 * o4 + (jt * x if x != 0.0 else 0.0)
        n4 = 1 if q > q_hi else (-1 if q < q_lo else 0)
        if n1 == s1 and n2 == s2 and n3 == s3 and n4 == s4:
            break
        s1, s2, s3, s4 = n1, n2, n3, n4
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
