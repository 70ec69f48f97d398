"""The paper's total disturbance (eq 6's zeta) at a plant state: the truth an ESO is judged against.

``total_disturbance_nm`` works it out from a state and a command alone,
for tests and tools. The served and offline plants (sitl/plant/sim_plant.py)
take the same value from sitl/plant/dynamics.py ``step_zeta``, which has the
rotor accelerations at hand as it starts the step; the two agree to
rounding (tests/test_plant.py).
"""

from __future__ import annotations

from autopilot.core.frames import Vec3
from autopilot.core.vehicle import Vehicle
from sitl.plant import motor
from sitl.plant.rotors import clip01
from sitl.plant.state import PlantModel, PlantState, model_for


def total_disturbance_nm(vehicle: Vehicle | PlantModel, state: PlantState, ext_torque_nm: Vec3,
                         motor_cmd: tuple[float, ...] | list[float] | None = None) -> Vec3:
    """Paper's total disturbance zeta = -w x J w + G_a + xi, body FRD, N m.

    G_a is the rotor gyroscopic torque -w x H_r; with ``motor_cmd`` given it
    also includes the rotor-acceleration reaction J_r sum(s_i dOmega_i/dt) e3
    (zero when tau_m == 0), with the rotors' actual acceleration at ``state``:
    the lag's, or what the motor's torque allows (sitl/plant/motor.py), toward
    the command times the top speed the battery leaves. This is what an ESO fed
    the allocator's torque (thrust moments + k_m drag torques) should estimate.
    """
    m = model_for(vehicle)
    wx, wy, wz = state.rate_rad_s
    o = state.rotor_speed_rad_s
    s = m.s
    hz = -m.j_r * (s[0] * o[0] + s[1] * o[1] + s[2] * o[2] + s[3] * o[3])
    react = 0.0
    lim = m.motor
    if motor_cmd is not None and lim is not None:
        u = (clip01(motor_cmd[0]), clip01(motor_cmd[1]), clip01(motor_cmd[2]), clip01(motor_cmd[3]))
        top = m.top_speed_rad_s(state.charge, u, o)
        react = m.j_r * motor.reaction_accel(lim, o, (u[0] * top, u[1] * top, u[2] * top, u[3] * top), s)
    elif motor_cmd is not None and m.tau_m > 0.0:
        k = m.j_r / m.tau_m
        react = k * sum(s[i] * (clip01(motor_cmd[i]) * m.omega_max - o[i]) for i in range(4))
    return (
        -m.djx * wy * wz - wy * hz + ext_torque_nm[0],
        -m.djy * wz * wx + wx * hz + ext_torque_nm[1],
        -m.djz * wx * wy + react + ext_torque_nm[2],
    )
