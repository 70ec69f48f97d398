"""The rotor layout a vehicle file declares, as the allocator and the motor model use it (issue 14 item 2).

Not in the paper, whose vehicle is one quad-X. A vehicle file lists, per output
index, the rotor's body position and spin direction, as PX4's
``CA_ROTORn_PX/PY/PZ`` and the sign of ``CA_ROTORn_KM`` do (FRD, metres; CCW
seen from above yaws the body +z by its drag). Without a list it is PX4's
quad-X of ``arm_length_m``.

The flight core works in one **canonical order**: the two counter-clockwise
rotors first, then the two clockwise ones, each pair in output-index order.
A layout is accepted when each spin direction's two rotors sit opposite each
other about the centre of mass (p2 = -p1, p4 = -p3 in x and y). That covers
every quad-X, stretched X, H and wide-X frame in any motor order (PX4's,
Betaflight's, ArduPilot's), and it is what keeps pure collective and pure yaw
free of roll and pitch: equal thrusts make no torque, and the yaw split
(+y on the CCW pair, -y on the CW pair) makes none either. A frame whose
rotors are not point-symmetric (a centre of mass off the rotors' centre) is
refused with the reason, not flown with a wrong mixer.

Roll/pitch split: rotor 1 of the canonical order takes +r1, rotor 2 -r1,
rotor 3 +r3, rotor 4 -r3. With p = (p_x, p_y) rotor 1's position and q rotor
3's, tau_x = sum(-y_i T_i) = -2 p_y r1 - 2 q_y r3 and tau_y = sum(x_i T_i) =
2 p_x r1 + 2 q_x r3, so with D = 4 (p_x q_y - p_y q_x):
r1 = 2 (q_x tau_x + q_y tau_y) / D and r3 = -2 (p_x tau_x + p_y tau_y) / D.
PX4's quad-X of arm L gives r1 = (tau_y - tau_x) / (4 a), r3 = (tau_y + tau_x) / (4 a), a = L / sqrt(2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.core.frames import Vec3

Quad = tuple[float, float, float, float]
IDENTITY = (0, 1, 2, 3)
# Positions from a file are typed to the millimetre: opposite rotors must match to 1 mm.
SYMMETRY_TOL_M = 1e-3
# Pairs closer to collinear than this (|D| / 4 against the arms' product) leave an axis without authority.
COLLINEAR_MIN = 0.05


@dataclass(frozen=True, slots=True)
class RotorLayout:
    """The canonical order and the split's coefficients (see the module docstring)."""

    order: tuple[int, int, int, int]  # canonical rotor k is output index order[k]
    p_m: tuple[float, float]  # canonical rotor 1's (x, y); rotor 2 is at -p
    q_m: tuple[float, float]  # canonical rotor 3's (x, y); rotor 4 is at -q
    r1_coef: tuple[float, float]  # r1 = r1_coef . (tau_x, tau_y)
    r3_coef: tuple[float, float]

    @property
    def identity(self) -> bool:
        return self.order == IDENTITY

    def to_output(self, canonical: Quad) -> Quad:
        """Per-rotor values in canonical order -> output-index order."""
        out = [0.0, 0.0, 0.0, 0.0]
        for k, i in enumerate(self.order):
            out[i] = canonical[k]
        return (out[0], out[1], out[2], out[3])

    def to_canonical(self, output: Quad) -> Quad:
        o = self.order
        return (output[o[0]], output[o[1]], output[o[2]], output[o[3]])

    def torque_per_unit(self, torque_coef_m: float) -> tuple[Quad, Quad, Quad]:
        """Each canonical rotor's thrust change (N) per N m of roll, of pitch and of yaw, the others at zero."""
        (ax, ay), (bx, by) = self.r1_coef, self.r3_coef
        yaw = 1.0 / (4.0 * torque_coef_m) if torque_coef_m > 0.0 else 0.0
        return ((ax, -ax, bx, -bx), (ay, -ay, by, -by), (yaw, yaw, -yaw, -yaw))

    def torque_bounds_nm(self, rotor_thrust_max_n: float, torque_coef_m: float) -> Vec3:
        """Largest torque each axis gets with the other two at zero: with the collective free, rotor thrusts
        c + k d_i must all fit in [0, T_max], so k = T_max / (max d - min d)."""
        bounds = []
        for d in self.torque_per_unit(torque_coef_m):
            span = max(d) - min(d)
            bounds.append(rotor_thrust_max_n / span if span > 0.0 else 0.0)
        return (bounds[0], bounds[1], bounds[2])


def quad_x_positions(arm_length_m: float) -> tuple[Vec3, Vec3, Vec3, Vec3]:
    """PX4's quad-X: 1 front-right, 2 rear-left, 3 front-left, 4 rear-right (body FRD)."""
    a = arm_length_m / math.sqrt(2.0)
    return ((a, a, 0.0), (-a, -a, 0.0), (a, -a, 0.0), (-a, a, 0.0))


QUAD_X_YAW_SIGNS: Quad = (1.0, 1.0, -1.0, -1.0)  # 1 and 2 counter-clockwise, 3 and 4 clockwise


def layout_of(positions_m: tuple[Vec3, ...], yaw_signs: tuple[float, ...]) -> RotorLayout:
    """The canonical order and split of a layout; ValueError, with the reason, for one the allocator cannot fly."""
    if len(positions_m) != 4 or len(yaw_signs) != 4:
        raise ValueError(f"rotors: a quadrotor has 4 rotors, got {len(positions_m)}")
    ccw = [i for i, s in enumerate(yaw_signs) if s > 0.0]
    cw = [i for i, s in enumerate(yaw_signs) if s < 0.0]
    if len(ccw) != 2 or len(cw) != 2:
        raise ValueError(f"rotors: need 2 counter-clockwise and 2 clockwise rotors, got {len(ccw)} and {len(cw)}")
    for pair, name in ((ccw, "counter-clockwise"), (cw, "clockwise")):
        (x1, y1, _), (x2, y2, _) = positions_m[pair[0]], positions_m[pair[1]]
        if abs(x1 + x2) > SYMMETRY_TOL_M or abs(y1 + y2) > SYMMETRY_TOL_M:
            raise ValueError(f"rotors: the {name} rotors {pair[0] + 1} and {pair[1] + 1} are not opposite each "
                             f"other about the centre of mass ({x1:g}, {y1:g}) and ({x2:g}, {y2:g}): "
                             f"equal thrusts would roll or pitch the vehicle")
    order = (ccw[0], ccw[1], cw[0], cw[1])
    px, py, _ = positions_m[order[0]]
    qx, qy, _ = positions_m[order[2]]
    d = 4.0 * (px * qy - py * qx)
    reach = math.hypot(px, py) * math.hypot(qx, qy)
    if not reach > 0.0 or abs(d) / 4.0 < COLLINEAR_MIN * reach:
        raise ValueError("rotors: the two pairs lie (nearly) on one line: roll or pitch would have no authority")
    return RotorLayout(order, (px, py), (qx, qy), (2.0 * qx / d, 2.0 * qy / d), (-2.0 * px / d, -2.0 * py / d))
