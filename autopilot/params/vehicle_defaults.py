"""The parameter defaults a vehicle file decides (issue 14): its hover thrust and its rotors' lag.

PX4 ships one MPC_THR_HOVER for every airframe and learns the rest in flight; our daemon knows its
vehicle from the file it is started with, so the defaults follow that file instead of the paper
vehicle's constants. A parameter the user set (params.yaml, PARAM_SET) still wins: these replace the
registry's defaults before the parameter file is read (autopilot/daemon/lifecycle.py).
"""

from __future__ import annotations

from autopilot.core.vehicle import Vehicle


def vehicle_defaults(vehicle: Vehicle) -> dict[str, float]:
    """``MPC_THR_HOVER``: the collective that carries the weight, as a fraction of the four rotors' full
    thrust (PX4's normalised thrust; 0.317 for config/vehicle.yaml). ``ADRC_MOTOR_TAU``: the vehicle's
    rotor time constant."""
    return {"MPC_THR_HOVER": vehicle.hover_thrust_n / (4.0 * vehicle.rotor_thrust_max_n),
            "ADRC_MOTOR_TAU": vehicle.motor_time_constant_s}
