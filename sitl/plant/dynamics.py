"""The SITL plant: a pure 6-DOF quadrotor rigid body with rotor states (paper eq 6).

Owns the "real" vehicle physics and nothing else: no I/O, no clocks, no RNG.
``step`` maps (state, motor commands, external torque, dt) to the next state.

Rotation is the paper's eq 6 with J kept on the left (paper-notes "Plant"):

    J w_dot = tau - w x (J w) - w x H_r + J_r sum(s_i dOmega_i/dt) e3 + xi(t)

with tau the thrust moments r_i x F_i plus the rotor drag torques
s_i k_m T_i e3, H_r = -J_r sum(s_i Omega_i) e3 the rotors' angular momentum
(a CCW rotor, s_i = +1, spins about -z in FRD), and xi the external torque.
Translation: v_dot = g e3 + R(q) (0, 0, -sum T_i) / m - c |v| v / m.

Frames and units follow autopilot/core/frames.py: NED world, FRD body, Hamilton
scalar-first q rotating body -> world, SI units. Rotors by output index.

Integration: fixed-step RK4 over ``substeps`` sub-steps with the command and
external torque held (ZOH). The rotor lag dOmega/dt = (Omega_cmd - Omega)/tau_m
is linear with a held input, so it is solved exactly (exponential) at the RK4
stage times instead of being approximated; the rigid body sees the exact
rotor speeds and accelerations at each stage. A motor (``kv_rpm_v`` > 0)
limits that acceleration to its torque (sitl/plant/motor.py), and a battery
(``cells`` > 0) makes Omega_cmd the command times the top speed its sagging
voltage leaves (sitl/plant/battery.py). Without either: the ideal rotor, bit for bit.

The state and per-vehicle constants are sitl/plant/state.py, the rotors'
lag, thrust and torques sitl/plant/rotors.py; this module integrates them and owns
ground contact.

Ground contact (deliberately simple): the ground plane is z = 0. A sub-step
that ends at z >= 0 is clamped to z = 0 with no downward velocity and marks
the vehicle on the ground. While on the ground and the upward component of
thrust does not exceed the weight, the vehicle is at rest: velocity and body
rate zero, position and attitude held (an inelastic, non-sliding landing).
Once thrust exceeds weight it integrates freely again and lifts off.

Hot path in plain floats: numpy costs 5-30x more per tiny operation
(shared/design/performance-notes.md).
"""

from __future__ import annotations

import logging
import math

from autopilot.core.frames import QUAT_IDENTITY, Quat, Vec3, q_rotate_inv
from autopilot.core.vehicle import Vehicle
from sitl.plant import motor, supply
from sitl.plant.rotors import clip01, forcing, hover_rotor_speed_rad_s, lag_factors
from sitl.plant.state import PlantModel, PlantState, model_for

log = logging.getLogger(__name__)

_INF = math.inf


def _finite_or_zero(x: float) -> float:
    return x if -_INF < x < _INF else 0.0


def _deriv(m: PlantModel, pz: float, vx: float, vy: float, vz: float,
           qw: float, qx: float, qy: float, qz: float, wx: float, wy: float, wz: float,
           f: tuple[float, ...]) -> tuple[float, ...]:
    """(v_dot, q_dot, w_dot) as a flat 10-tuple; p_dot is v."""
    thrust, tx, ty, tzd, ox, oy, oz, hz = f
    if m.ground_effect:
        k = m.ground_effect_gain(pz)
        thrust *= k
        tx *= k
        ty *= k
        tzd *= k
    a = -thrust * m.inv_mass
    ax = a * 2.0 * (qx * qz + qw * qy)
    ay = a * 2.0 * (qy * qz - qw * qx)
    az = a * (1.0 - 2.0 * (qx * qx + qy * qy)) + m.g
    if m.drag_k > 0.0:
        c = m.drag_k * math.sqrt(vx * vx + vy * vy + vz * vz)
        ax -= c * vx
        ay -= c * vy
        az -= c * vz
    return (
        ax, ay, az,
        0.5 * (-qx * wx - qy * wy - qz * wz),
        0.5 * (qw * wx - qz * wy + qy * wz),
        0.5 * (qz * wx + qw * wy - qx * wz),
        0.5 * (-qy * wx + qx * wy + qw * wz),
        # -w x H_r with H_r = (0, 0, hz) is (-wy hz, wx hz, 0).
        (tx + ox - m.djx * wy * wz - wy * hz) * m.inv_jx,
        (ty + oy - m.djy * wz * wx + wx * hz) * m.inv_jy,
        (tzd + oz - m.djz * wx * wy) * m.inv_jz,
    )


def step(vehicle: Vehicle | PlantModel, state: PlantState, motor_cmd: tuple[float, ...] | list[float],
         ext_torque_nm: Vec3, dt_s: float, substeps: int = 4) -> PlantState:
    """Advance ``state`` by ``dt_s`` with motor commands and external torque held.

    ``motor_cmd``: four normalised commands by output index; clipped to
    [0, 1], non-finite -> 0. ``ext_torque_nm``: xi(t) in body FRD, N m
    (non-finite components -> 0). Raises ValueError for dt_s <= 0 or substeps < 1.
    """
    return step_zeta(vehicle, state, motor_cmd, ext_torque_nm, dt_s, substeps)[0]


def step_zeta(vehicle: Vehicle | PlantModel, state: PlantState, motor_cmd: tuple[float, ...] | list[float],
              ext_torque_nm: Vec3, dt_s: float, substeps: int = 4) -> tuple[PlantState, Vec3]:
    """``step``, and the paper's total disturbance at ``state`` under ``motor_cmd`` (sitl/plant/zeta.py's
    ``total_disturbance_nm``, from the rotor accelerations the step starts with: the served plant logs it
    every step, and working those out twice cost the realistic rotor ~5 us)."""
    if not (0.0 < dt_s < _INF) or substeps < 1:
        raise ValueError(f"step needs dt_s > 0 and substeps >= 1, got dt_s={dt_s!r}, substeps={substeps!r}")
    m = model_for(vehicle)
    lim = m.motor  # None: the idealised rotor, the lag alone
    u1, u2, u3, u4 = clip01(motor_cmd[0]), clip01(motor_cmd[1]), clip01(motor_cmd[2]), clip01(motor_cmd[3])
    wmax = m.omega_max if m.pack is None else m.top_speed_rad_s(state.charge, (u1, u2, u3, u4),
                                                                state.rotor_speed_rad_s)
    c1, c2, c3, c4 = u1 * wmax, u2 * wmax, u3 * wmax, u4 * wmax
    ex, ey, ez = (_finite_or_zero(ext_torque_nm[0]), _finite_or_zero(ext_torque_nm[1]),
                  _finite_or_zero(ext_torque_nm[2]))
    h = dt_s / substeps
    h2, h6 = 0.5 * h, h / 6.0
    tau = m.tau_m
    e_half, e_full, inv_tau = lag_factors(h, tau)

    px, py, pz = state.pos_ned_m
    vx, vy, vz = state.vel_ned_m_s
    qw, qx, qy, qz = state.q
    wx, wy, wz = state.rate_rad_s
    o1, o2, o3, o4 = state.rotor_speed_rad_s
    on_ground = state.on_ground
    dvx = dvy = dvz = 0.0  # velocity removed by ground contact this step
    if tau <= 0.0 and lim is None:
        o1, o2, o3, o4 = c1, c2, c3, c4
    # Deviations from the command decay as e^(-t/tau): Omega = c + g e, dOmega/dt = -g e / tau.
    g1, g2, g3, g4 = o1 - c1, o2 - c2, o3 - c3, o4 - c4
    it = -inv_tau
    if lim is None:
        f0 = forcing(m, o1, o2, o3, o4, g1 * it, g2 * it, g3 * it, g4 * it, ex, ey, ez)
    else:  # the motor's torque limits the lag (sitl/plant/motor.py); q: each motor's torque, a: within limits
        if lim.h != h:
            lim.prepare(h)
        e_step = e_full ** substeps
        (d1, q1, a1, b1), (d2, q2, a2, b2), (d3, q3, a3, b3), (d4, q4, a4, b4) = (
            motor.begin(lim, o1, g1, it, e_step), motor.begin(lim, o2, g2, it, e_step),
            motor.begin(lim, o3, g3, it, e_step), motor.begin(lim, o4, g4, it, e_step))
        f0 = forcing(m, o1, o2, o3, o4, d1, d2, d3, d4, ex, ey, ez)
        ideal = b1 and b2 and b3 and b4  # the lag within the limits all step: the idealised rotor's step
        if not ideal:  # each rotor's path over the step, the stages the rigid body integrates with
            g1, r1, p1 = motor.rotor_path(lim, c1, g1, q1, a1, e_half, e_full, it, h, substeps, b1)
            g2, r2, p2 = motor.rotor_path(lim, c2, g2, q2, a2, e_half, e_full, it, h, substeps, b2)
            g3, r3, p3 = motor.rotor_path(lim, c3, g3, q3, a3, e_half, e_full, it, h, substeps, b3)
            g4, r4, p4 = motor.rotor_path(lim, c4, g4, q4, a4, e_half, e_full, it, h, substeps, b4)
            uq = u1 * r1 + u2 * r2 + u3 * r3 + u4 * r4  # sum over sub-steps of sum_i u_i (mean torque)
    f_start = f0

    for k in range(0, 4 * substeps, 4):
        if lim is None or ideal:
            gm1, gm2, gm3, gm4 = g1 * e_half, g2 * e_half, g3 * e_half, g4 * e_half
            g1, g2, g3, g4 = g1 * e_full, g2 * e_full, g3 * e_full, g4 * e_full
            fm = forcing(m, c1 + gm1, c2 + gm2, c3 + gm3, c4 + gm4,
                          gm1 * it, gm2 * it, gm3 * it, gm4 * it, ex, ey, ez)
            f1 = forcing(m, c1 + g1, c2 + g2, c3 + g3, c4 + g4,
                          g1 * it, g2 * it, g3 * it, g4 * it, ex, ey, ez)
        else:
            j1, j2, j3 = k + 1, k + 2, k + 3
            fm = forcing(m, p1[k], p2[k], p3[k], p4[k], p1[j1], p2[j1], p3[j1], p4[j1], ex, ey, ez)
            f1 = forcing(m, p1[j2], p2[j2], p3[j2], p4[j2], p1[j3], p2[j3], p3[j3], p4[j3], ex, ey, ez)

        if on_ground:
            up_thrust = f0[0] * m.ground_effect_gain(pz) * (1.0 - 2.0 * (qx * qx + qy * qy))
            if up_thrust <= m.weight:
                dvx, dvy, dvz = dvx - vx, dvy - vy, dvz - vz
                vx = vy = vz = wx = wy = wz = 0.0
                pz = 0.0
                f0 = f1
                continue

        k1 = _deriv(m, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, f0)
        v2x, v2y, v2z = vx + h2 * k1[0], vy + h2 * k1[1], vz + h2 * k1[2]
        k2 = _deriv(m, pz + h2 * vz, v2x, v2y, v2z, qw + h2 * k1[3], qx + h2 * k1[4], qy + h2 * k1[5],
                    qz + h2 * k1[6], wx + h2 * k1[7], wy + h2 * k1[8], wz + h2 * k1[9], fm)
        v3x, v3y, v3z = vx + h2 * k2[0], vy + h2 * k2[1], vz + h2 * k2[2]
        k3 = _deriv(m, pz + h2 * v2z, v3x, v3y, v3z, qw + h2 * k2[3], qx + h2 * k2[4], qy + h2 * k2[5],
                    qz + h2 * k2[6], wx + h2 * k2[7], wy + h2 * k2[8], wz + h2 * k2[9], fm)
        v4x, v4y, v4z = vx + h * k3[0], vy + h * k3[1], vz + h * k3[2]
        k4 = _deriv(m, pz + h * v3z, v4x, v4y, v4z, qw + h * k3[3], qx + h * k3[4], qy + h * k3[5],
                    qz + h * k3[6], wx + h * k3[7], wy + h * k3[8], wz + h * k3[9], f1)

        px += h6 * (vx + 2.0 * (v2x + v3x) + v4x)
        py += h6 * (vy + 2.0 * (v2y + v3y) + v4y)
        pz += h6 * (vz + 2.0 * (v2z + v3z) + v4z)
        vx += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
        vy += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
        vz += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
        qw += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
        qx += h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4])
        qy += h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5])
        qz += h6 * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6])
        wx += h6 * (k1[7] + 2.0 * (k2[7] + k3[7]) + k4[7])
        wy += h6 * (k1[8] + 2.0 * (k2[8] + k3[8]) + k4[8])
        wz += h6 * (k1[9] + 2.0 * (k2[9] + k3[9]) + k4[9])
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        if n > 1e-12 and n < _INF:
            n = 1.0 / n
            qw, qx, qy, qz = qw * n, qx * n, qy * n, qz * n
        else:  # unreachable with finite inputs; keep the state usable rather than NaN
            log.warning("plant quaternion degenerated (norm %r); reset to identity", n)
            qw, qx, qy, qz = QUAT_IDENTITY
        if pz >= 0.0:
            pz = 0.0
            if vz > 0.0:
                dvz -= vz
                vz = 0.0
            on_ground = True
        else:
            on_ground = False
        f0 = f1

    inv_dt = 1.0 / dt_s
    charge, current = state.charge, state.pack_current_a
    if lim is not None:
        if ideal:  # the lag's mean torque J_r dOmega/dt + k_drag Omega^2, Omega taken linear over the step
            uq = supply.lag_duty_torque(lim, (u1, u2, u3, u4), state.rotor_speed_rad_s,
                                       (c1 + g1, c2 + g2, c3 + g3, c4 + g4), dt_s) * substeps
        current = supply.pack_current_a(lim, uq / substeps, u1 + u2 + u3 + u4)
        if m.pack is not None:
            charge = m.pack.drained(charge, current, dt_s)
    # zeta = -w x J w + G_a + xi at the start: f_start holds H_r (hz) and xi_z plus the rotors' reaction.
    w0x, w0y, w0z = state.rate_rad_s
    hz = f_start[7]
    zeta = (-m.djx * w0y * w0z - w0y * hz + ex, -m.djy * w0z * w0x + w0x * hz + ey,
            -m.djz * w0x * w0y + f_start[6])
    return PlantState(state.t_s + dt_s, (px, py, pz), (vx, vy, vz), (qw, qx, qy, qz), (wx, wy, wz),
                      (c1 + g1, c2 + g2, c3 + g3, c4 + g4), on_ground, (dvx * inv_dt, dvy * inv_dt, dvz * inv_dt),
                      charge, current), zeta


def specific_force_body_m_s2(vehicle: Vehicle | PlantModel, state: PlantState) -> Vec3:
    """What an ideal accelerometer reads: non-gravitational force / m, body FRD, m/s^2.

    (0, 0, -g) level at rest on the ground and in hover, ~0 in free fall.
    """
    m = model_for(vehicle)
    thrust = m.k_f * sum(o * o for o in state.rotor_speed_rad_s) * m.ground_effect_gain(state.pos_ned_m[2])
    _, qx, qy, _ = state.q
    cx, cy, cz = state.contact_accel_ned_m_s2
    if state.on_ground and thrust * (1.0 - 2.0 * (qx * qx + qy * qy)) <= m.weight:
        # Ground reaction plus thrust exactly cancel gravity: the reading is -g e3 seen in body,
        # plus the jolt of a touchdown in this step.
        return q_rotate_inv(state.q, (cx, cy, cz - m.g))
    if cx or cy or cz:
        jx, jy, jz = q_rotate_inv(state.q, (cx, cy, cz))
    else:
        jx = jy = jz = 0.0
    if m.drag_k <= 0.0:
        return (jx, jy, jz - thrust * m.inv_mass)
    vx, vy, vz = state.vel_ned_m_s
    c = -m.drag_k * math.sqrt(vx * vx + vy * vy + vz * vz)
    dx, dy, dz = q_rotate_inv(state.q, (c * vx, c * vy, c * vz))
    return (dx + jx, dy + jy, dz + jz - thrust * m.inv_mass)


def hover_state(vehicle: Vehicle | PlantModel, altitude_m: float, q: Quat = QUAT_IDENTITY,
                t_s: float = 0.0) -> PlantState:
    """Airborne at ``altitude_m`` above the ground at rest, rotors at hover speed."""
    if not (0.0 < altitude_m < _INF):
        raise ValueError(f"hover altitude must be > 0 m, got {altitude_m!r}")
    m = model_for(vehicle)
    w = hover_rotor_speed_rad_s(m)
    return PlantState(t_s, (0.0, 0.0, -float(altitude_m)), (0.0, 0.0, 0.0), q, (0.0, 0.0, 0.0),
                      (w, w, w, w), False, charge=m.charge_start, pack_current_a=m.hover_current_a)


def ground_state(vehicle: Vehicle | PlantModel, t_s: float = 0.0, q: Quat = QUAT_IDENTITY) -> PlantState:
    """At rest on the ground at the origin, rotors stopped; level unless ``q`` says otherwise
    (a vehicle left on a slope or knocked over, which arming must refuse); the pack at its starting charge."""
    return PlantState(t_s, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), q, (0.0, 0.0, 0.0),
                      (0.0, 0.0, 0.0, 0.0), True, charge=model_for(vehicle).charge_start)
