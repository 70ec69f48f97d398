"""The rotors: command clipping, motor lag, thrust and torques of four rotors by output index.

Owns the rotor side of paper eq 6: rotor speed follows the command through a
first-order lag dOmega/dt = (Omega_cmd - Omega)/tau_m, thrust T_i = k_f
Omega_i^2 acts at the rotor positions, drag torque s_i k_m T_i about z, the
reaction J_r sum(s_i dOmega_i/dt) e3 of spinning rotors up, and the rotors'
angular momentum H_r = -J_r sum(s_i Omega_i) e3 (a CCW rotor, s_i = +1, spins
about -z in FRD). The rigid-body integration that uses them is sitl/plant/dynamics.py.

Hot path in plain floats: numpy costs 5-30x more per tiny operation
(shared/design/performance-notes.md).
"""

from __future__ import annotations

import math

from autopilot.core.vehicle import Vehicle
from sitl.plant.state import PlantModel, model_for

_INF = math.inf

Motors = tuple[float, float, float, float]  # normalised commands [0, 1], by output index
MOTORS_OFF: Motors = (0.0, 0.0, 0.0, 0.0)


def clip01(u: float) -> float:
    """A motor command clipped to [0, 1]; NaN and +inf are corrupt commands and give 0 (motor off)."""
    # NaN fails every comparison and lands on 0; +inf is a corrupt command, not "full".
    if u >= 1.0:
        return 1.0 if u != _INF else 0.0
    if u > 0.0:
        return u
    return 0.0


def lag_factors(h_s: float, tau_s: float) -> tuple[float, float, float]:
    """(e^(-h/2tau), e^(-h/tau), 1/tau) for a sub-step of ``h_s``: with a held command the lag is linear,
    so the deviation from the command decays exactly by these factors at the RK4 stage times.
    All zero for instantaneous motors (speed equals the command, no acceleration reaction)."""
    if tau_s > 0.0:
        h2 = 0.5 * h_s
        return math.exp(-h2 / tau_s), math.exp(-h_s / tau_s), 1.0 / tau_s
    return 0.0, 0.0, 0.0


def forcing(m: PlantModel, o1: float, o2: float, o3: float, o4: float,
             d1: float, d2: float, d3: float, d4: float,
             ex: float, ey: float, ez: float) -> tuple[float, ...]:
    """(T, tx, ty, tz_drag, ox, oy, oz, hz) at rotor speeds o and accelerations d.

    Thrust-proportional terms first (ground effect scales them later), then
    external + rotor-acceleration reaction torques, then H_r about z.
    """
    kf, jr, rx, ry, s = m.k_f, m.j_r, m.rx, m.ry, m.s
    t1, t2, t3, t4 = kf * o1 * o1, kf * o2 * o2, kf * o3 * o3, kf * o4 * o4
    return (
        t1 + t2 + t3 + t4,
        -(ry[0] * t1 + ry[1] * t2 + ry[2] * t3 + ry[3] * t4),  # (r x (0,0,-T))_x = -ry T
        rx[0] * t1 + rx[1] * t2 + rx[2] * t3 + rx[3] * t4,  # (r x (0,0,-T))_y = +rx T
        m.k_m * (s[0] * t1 + s[1] * t2 + s[2] * t3 + s[3] * t4),
        ex, ey, ez + jr * (s[0] * d1 + s[1] * d2 + s[2] * d3 + s[3] * d4),
        -jr * (s[0] * o1 + s[1] * o2 + s[2] * o3 + s[3] * o4),
    )


def hover_rotor_speed_rad_s(vehicle: Vehicle | PlantModel) -> float:
    """Rotor speed at which four equal rotors carry the weight (out of ground effect)."""
    m = model_for(vehicle)
    return math.sqrt(m.weight / (4.0 * m.k_f))


def hover_command(vehicle: Vehicle | PlantModel) -> float:
    """Normalised motor command that hovers, out of ground effect (rotor speed is linear in it), on the
    pack at its starting charge carrying the hover current (dynamics.hover_state's pack), if it has one."""
    m = model_for(vehicle)
    return hover_rotor_speed_rad_s(m) / m.hover_top_rad_s
