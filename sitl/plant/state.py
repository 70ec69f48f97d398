"""The plant's state and its per-vehicle constants: ``PlantState``, ``PlantModel``, ``model_for``.

``PlantState`` is the full truth the SITL integrates (NED position and
velocity, body->NED quaternion, FRD body rate, rotor speeds, ground contact,
the battery's charge and current);
``PlantModel`` holds what the integrator needs of a ``Vehicle`` as plain
floats, built once per vehicle so the RK4 loop only does arithmetic.
Frames and units follow autopilot/core/frames.py.

The battery's charge lives here rather than in ``SimPlant`` so that the step
stays ``step(state, command, dt) -> state``: the charge that sets this step's
open-circuit voltage is an input like the rotor speeds, and a state copied or
replayed flies on with the same pack. The pack current is an output (the
step's mean, for telemetry): each step solves its own sag from the rotor
speeds and commands it starts with (sitl/plant/motor.py).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from autopilot.core.frames import Quat, Vec3
from autopilot.core.vehicle import Vehicle
from sitl.plant.battery import Pack, pack_from
from sitl.plant.motor import MotorLimits, limits_from
from sitl.plant.supply import supplied_top_speed

log = logging.getLogger(__name__)

Vec4 = tuple[float, float, float, float]
_GE_CAP = 1.5  # ground-effect thrust gain never exceeds this (model breaks down very close)


@dataclass(frozen=True, slots=True)
class PlantState:
    """Full plant state at time ``t_s``."""

    t_s: float
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    q: Quat  # body -> NED
    rate_rad_s: Vec3  # body FRD
    rotor_speed_rad_s: Vec4  # by output index, >= 0
    on_ground: bool
    # Mean acceleration the ground reaction imposed over the last step (NED, m/s^2): a
    # touchdown stops the vehicle within a step, and an accelerometer feels that jolt;
    # without it the estimator integrates the descent on through the landing.
    contact_accel_ned_m_s2: Vec3 = (0.0, 0.0, 0.0)
    # The battery (sitl/plant/battery.py): state of charge [0, 1], which stays put without a pack, and the
    # pack current over the last step, A (sitl/plant/motor.py; 0 with the idealised rotor).
    charge: float = 1.0
    pack_current_a: float = 0.0


class PlantModel:
    """Per-vehicle constants precomputed once so the RK4 loop only does arithmetic."""

    __slots__ = ("vehicle", "inv_mass", "g", "jx", "jy", "jz", "inv_jx", "inv_jy", "inv_jz",
                 "djx", "djy", "djz", "k_f", "k_m", "j_r", "tau_m", "omega_max", "drag_k",
                 "ground_effect", "ge_r4", "ge_hmin", "rx", "ry", "s", "weight", "motor", "pack",
                 "hover_top_rad_s", "hover_current_a", "_top_key", "_top")

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle
        self.inv_mass, self.g = 1.0 / vehicle.mass_kg, vehicle.gravity_m_s2
        self.weight = vehicle.mass_kg * vehicle.gravity_m_s2
        self.jx, self.jy, self.jz = (float(j) for j in vehicle.inertia_kg_m2)
        self.inv_jx, self.inv_jy, self.inv_jz = 1.0 / self.jx, 1.0 / self.jy, 1.0 / self.jz
        # Gyroscopic coupling of a diagonal J: (w x J w) = (djx wy wz, djy wz wx, djz wx wy).
        self.djx, self.djy, self.djz = self.jz - self.jy, self.jx - self.jz, self.jy - self.jx
        self.k_f, self.k_m, self.j_r = vehicle.thrust_coef_n_s2, vehicle.torque_coef_m, vehicle.rotor_inertia_kg_m2
        self.tau_m, self.omega_max = vehicle.motor_time_constant_s, vehicle.rotor_speed_max_rad_s
        self.drag_k = vehicle.drag_coef_n_s2_m2 / vehicle.mass_kg
        self.ground_effect = bool(vehicle.ground_effect)
        self.ge_r4, self.ge_hmin = vehicle.rotor_radius_m / 4.0, vehicle.rotor_radius_m / 2.0
        pos = vehicle.rotor_positions_m()
        self.rx, self.ry = tuple(p[0] for p in pos), tuple(p[1] for p in pos)
        self.s = vehicle.rotor_yaw_signs()
        # Motor and battery, None for the idealised rotor and supply (sitl/plant/motor.py, battery.py).
        self.motor: MotorLimits | None = limits_from(vehicle)
        self.pack: Pack | None = pack_from(vehicle.battery)  # Vehicle checks a pack comes with a motor
        self.hover_top_rad_s, self.hover_current_a = self._hover_supply()
        self._top_key: tuple[float, Vec4, Vec4] | None = None  # the last top speed asked for, and its answer
        self._top = 0.0

    def top_speed_rad_s(self, charge: float, u: Vec4, speeds: Vec4) -> float:
        """Rotor speed at command 1 at the start of a step toward the commands ``u`` from ``speeds``:
        rotor_speed_max_rad_s on the pack's rated voltage, scaled by its terminal voltage under the current
        the step starts with (sitl/plant/supply.py ``supplied_top_speed``); rotor_speed_max_rad_s itself
        without a pack."""
        p, lim = self.pack, self.motor
        if p is None or lim is None:
            return self.omega_max
        key = (charge, u, speeds)
        if key != self._top_key:  # the step and its zeta (SimPlant.advance) ask for the same start
            self._top_key = key
            self._top = supplied_top_speed(lim, p.open_circuit_v(charge), p.r_ohm, self.omega_max / p.v_rated,
                                           u, speeds)
        return self._top

    def _hover_supply(self) -> tuple[float, float]:
        """(top speed, pack current) while four rotors hold hover speed on a pack at its starting charge:
        each motor gives the drag torque k_drag Omega_h^2 at duty Omega_h / top, so the pack carries
        I V = 4 Omega_h V_rated (Q_h / Kt + I0) / Omega_max at every voltage V."""
        w = (self.weight / (4.0 * self.k_f)) ** 0.5
        lim, p = self.motor, self.pack
        if lim is None:
            return self.omega_max, 0.0
        i_motor = lim.k_drag * w * w * lim.inv_kt + lim.i0
        if p is None:
            return self.omega_max, 4.0 * (w / self.omega_max) * i_motor
        current = p.steady_current_a(p.charge_start, 4.0 * w * p.v_rated * i_motor / self.omega_max)
        return self.omega_max * p.terminal_v(p.charge_start, current) / p.v_rated, current

    @property
    def charge_start(self) -> float:
        return self.pack.charge_start if self.pack is not None else 1.0

    def ground_effect_gain(self, z_ned_m: float) -> float:
        """Cheeseman-Bennett 1/(1-(R/4h)^2); h held at >= R/2 so the gain stays continuous."""
        if not self.ground_effect:
            return 1.0
        h = -z_ned_m
        if h < self.ge_hmin:
            h = self.ge_hmin
        r = self.ge_r4 / h
        k = 1.0 / (1.0 - r * r)
        return k if k < _GE_CAP else _GE_CAP


_MODELS: dict[int, PlantModel] = {}


def model_for(vehicle: Vehicle | PlantModel) -> PlantModel:
    """The cached PlantModel of ``vehicle`` (identity-keyed: hashing a Vehicle costs µs)."""
    if type(vehicle) is PlantModel:
        return vehicle
    m = _MODELS.get(id(vehicle))
    if m is None or m.vehicle is not vehicle:
        if len(_MODELS) > 64:  # bounded: tests build many vehicles
            _MODELS.clear()
        m = PlantModel(vehicle)  # type: ignore[arg-type]
        _MODELS[id(vehicle)] = m  # the model holds the vehicle, so its id is not reused
        log.debug("plant model built for vehicle %#x", id(vehicle))
    return m
