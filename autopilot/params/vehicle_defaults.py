"""The parameter defaults a vehicle file decides (issue 14): hover thrust, rotor lag and the flip's size.

PX4 ships one MPC_THR_HOVER for every airframe and learns the rest in flight; our daemon knows its
vehicle from the file it is started with, so the defaults follow that file instead of the paper
vehicle's constants. A parameter the user set (params.yaml, PARAM_SET) still wins: these replace the
registry's defaults before the parameter file is read (autopilot/daemon/lifecycle.py).

The flip's default (FLIP_W_MAX, FLIP_RAMP_T) is the paper's 26 rad/s and 0.2 s ramps (eq 14) where the
vehicle has the authority for them, and otherwise the largest that leaves margin under the flip check's
refusal (autopilot/core/flip_fit.py): its ramps ask at most FLIP_AUTHORITY_SHARE of the roll/pitch
angular acceleration, and they turn the vehicle through at most half a turn, so the flip still reaches
its peak rate: w D <= pi with D = w / (share alpha_max), i.e. w <= sqrt(pi share alpha_max).
"""

from __future__ import annotations

import math

from autopilot.core.flip import DOUBLE_FLIP
from autopilot.core.flip_fit import AUTHORITY_FRACTION
from autopilot.core.vehicle import Vehicle

FLIP_AUTHORITY_SHARE = 0.6  # of the axis's tau_max / J; the check refuses above AUTHORITY_FRACTION
assert FLIP_AUTHORITY_SHARE < AUTHORITY_FRACTION


def flip_size(vehicle: Vehicle) -> tuple[float, float]:
    """(FLIP_W_MAX rad/s, FLIP_RAMP_T s) for ``vehicle`` (see the module docstring)."""
    tb, j = vehicle.torque_bounds_nm(), vehicle.inertia_kg_m2
    usable = FLIP_AUTHORITY_SHARE * min(tb[0] / j[0], tb[1] / j[1])
    w = min(DOUBLE_FLIP.rate_max_rad_s, math.sqrt(math.pi * usable))
    return w, max(DOUBLE_FLIP.ramp_up_s, w / usable)


def vehicle_defaults(vehicle: Vehicle) -> dict[str, float]:
    """``MPC_THR_HOVER``: the collective that carries the weight, as a fraction of the four rotors' full
    thrust (PX4's normalised thrust; 0.317 for config/vehicle.yaml). ``ADRC_MOTOR_TAU``: the vehicle's
    rotor time constant. ``FLIP_W_MAX``, ``FLIP_RAMP_T``: ``flip_size``."""
    w, ramp = flip_size(vehicle)
    return {"MPC_THR_HOVER": vehicle.hover_thrust_n / (4.0 * vehicle.rotor_thrust_max_n),
            "ADRC_MOTOR_TAU": vehicle.motor_time_constant_s, "FLIP_W_MAX": w, "FLIP_RAMP_T": ramp}
