"""The simulated vehicle at the step rate: physics, sensors, disturbance and command delay, no I/O.

``SimPlant`` is the one plant both loops fly: the served one
(sitl/server/serve.py, built by sitl/server/plant_setup.py from the
``serve`` options) and the offline one (sitl/eval/offline.py); a scenario
becomes a ``SimPlant`` in sitl/eval/scenario.py ``sim_plant``. It takes
plain values, so it neither reads files nor knows the YAML schema:

- the start: at rest on the ground or hovering at ``altitude_m``, in the
  attitude ``q0``, with the commands "in flight" at the start (hover when
  airborne, off on the ground) filling the whole-step command delay;
- the seeded sensor model (home altitude AMSL for the barometer);
- the disturbance xi(t + ``disturbance_phase_s``) (sitl/plant/disturbance.py).

Simulated time is the step count times dt, so ``time_usec`` advances by
exactly 1/rate per step and never drifts. ``advance`` also leaves the
paper's total disturbance zeta (eq 6) at the step's start state in
``last_zeta_nm``, rotor-acceleration reaction included, so the ESO can be
judged against it.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

from autopilot.core.frames import QUAT_IDENTITY, ZERO3, Quat, Vec3
from autopilot.core.vehicle import Vehicle
from sitl.plant import dynamics as plant
from sitl.plant import rotors
from sitl.plant.disturbance import Disturbance
from sitl.plant.disturbance import torque_nm as disturbance_torque_nm
from sitl.plant.rotors import Motors
from sitl.plant.sensors import HOME_ALT_AMSL_M, ImuSample, SensorModel
from sitl.plant.state import model_for


class SimPlant:
    """Physics and sensors at the step rate: state, step counter, optional command delay."""

    def __init__(self, vehicle: Vehicle, *, rate_hz: float, n_steps: int, seed: int, disturbance: Disturbance,
                 altitude_m: float | None = None, q0: Quat = QUAT_IDENTITY, substeps: int = 4,
                 delay_steps: int = 0, home_alt_amsl_m: float = HOME_ALT_AMSL_M,
                 disturbance_phase_s: float = 0.0, name: str = "") -> None:
        """``altitude_m`` None: at rest on the ground (in the attitude ``q0``: level unless it tilts it, e.g.
        pre-arm tests); else hovering that high (> 0 m, else ValueError). ``n_steps`` is the run's length,
        which the loops read; the plant itself steps on as long as it is advanced."""
        self.model = model_for(vehicle)
        self.rate_hz = float(rate_hz)
        self.dt_s = 1.0 / self.rate_hz
        self.us_per_step = 1e6 / self.rate_hz
        self.n_steps = n_steps
        self.substeps = substeps
        self.seed = seed
        self.name = name
        self.sensors = SensorModel(vehicle.noise, seed, home_alt_amsl_m=home_alt_amsl_m)
        if altitude_m is not None:
            self.state = plant.hover_state(vehicle, altitude_m, q0)
        else:
            self.state = replace(plant.ground_state(vehicle), q=q0)
        self.dist = disturbance
        self.disturbance_phase_s = float(disturbance_phase_s)
        self.inertia: Vec3 = vehicle.inertia_kg_m2
        # Commands "in flight" at the start: hover when airborne, off on the ground.
        u0 = rotors.hover_command(vehicle) if altitude_m is not None else 0.0
        self.first_command: Motors = (u0, u0, u0, u0)
        self.delay: deque[Motors] | None = deque([self.first_command] * delay_steps) if delay_steps else None
        self.k = 0
        self.last_zeta_nm: Vec3 = ZERO3

    @property
    def t_s(self) -> float:
        return self.k * self.dt_s

    @property
    def time_usec(self) -> int:
        return round(self.k * self.us_per_step)

    def sample(self) -> ImuSample:
        return self.sensors.sample(self.model, self.state, self.dt_s)

    def advance(self, motors: Motors) -> Motors:
        """One physics step with ``motors`` (after the command delay); returns what was applied."""
        if self.delay is not None:
            self.delay.append(motors)
            motors = self.delay.popleft()
        dist = self.dist
        ext = (disturbance_torque_nm(dist, self.inertia, self.k * self.dt_s + self.disturbance_phase_s)
               if dist.kind != "none" else ZERO3)
        # The paper's total disturbance at this state (eq 6), logged so the ESO can be judged.
        self.state, self.last_zeta_nm = plant.step_zeta(self.model, self.state, motors, ext, self.dt_s,
                                                        self.substeps)
        self.k += 1
        return motors
