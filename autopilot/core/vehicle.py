"""Vehicle parameters shared by the plant and the controller's model of it.

Plant and controller each load a vehicle file, so a mismatch between the
model and the "real" vehicle is just two different files (paper sec 4:
"parametric uncertainties"). The paper gives g, m and J_xx = J_yy; every
other value is a stated, plausible choice documented in config/vehicle.yaml.
Fields, units and bounds are in ``autopilot.params.defs`` (VEHICLE_FIELDS);
``autopilot.params.vehicle_file`` loads a file into this dataclass.

Rotors are numbered by output index (HIL_ACTUATOR_CONTROLS 0..3). Their layout
is the file's ``rotors`` list (position and spin per output, as PX4's
``CA_ROTORn_*``); without one it is PX4's quad-X order (1 front-right,
2 rear-left, 3 front-left, 4 rear-right), rotors 1-2 counter-clockwise seen
from above and 3-4 clockwise, as in PX4's ``quad_x`` geometry
(autopilot/core/rotor_layout.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from autopilot.core.frames import Vec3
from autopilot.core.rotor_layout import QUAD_X_YAW_SIGNS, RotorLayout, layout_of, quad_x_positions


@dataclass(frozen=True)
class SensorNoise:
    """IMU and barometer noise (discrete, per sample standard deviations)."""

    gyro_noise_rad_s: float
    gyro_bias_walk_rad_s2: float
    accel_noise_m_s2: float
    accel_bias_walk_m_s3: float
    baro_noise_m: float


@dataclass(frozen=True)
class MotorSpec:
    """Motor and ESC of each rotor. ``kv_rpm_v`` 0 is the idealised rotor: the first-order lag only,
    as hard as commanded, at a fixed top speed."""

    kv_rpm_v: float  # motor velocity constant; Kt = 60 / (2 pi Kv) N m/A
    current_max_a: float  # ESC / motor current limit: spin-up torque at most Kt I_max
    no_load_current_a: float  # I0: current that produces no torque
    esc_brake: bool  # the ESC brakes on spin-down (else the rotor coasts down on its own drag)

    def __post_init__(self) -> None:
        if self.kv_rpm_v > 0.0 and not self.current_max_a > self.no_load_current_a:
            raise ValueError(f"current_max_a ({self.current_max_a} A) must exceed no_load_current_a "
                             f"({self.no_load_current_a} A): the motor would have no torque to spin up with")


@dataclass(frozen=True)
class BatterySpec:
    """The pack the motors run on. ``cells`` 0 is an ideal supply (no sag, the top speed fixed)."""

    cells: int  # in series
    capacity_ah: float
    internal_resistance_ohm: float  # the pack's, sag = I R
    charge_start: float  # state of charge at the start, [0, 1]

    def __post_init__(self) -> None:
        if self.cells > 0 and not self.capacity_ah > 0.0:
            raise ValueError(f"a pack of {self.cells} cells needs capacity_ah > 0")


@dataclass(frozen=True)
class ImuSpec:
    """What the IMU chip does to the truth besides white noise and bias (``SensorNoise``). All zeros is
    the idealised IMU: no vibration, no filter, sampled at the output rate, no range limit."""

    vibration_accel_m_s2: float  # rotor-synchronous accelerometer vibration at hover speed, amplitude per rotor
    vibration_gyro_rad_s: float  # the same on the gyro
    imbalance_spread: float  # each rotor's imbalance factor, from the seed, within 1 +- this
    blades: int  # blade-pass tone at blades x the rotor frequency
    blade_pass_ratio: float  # amplitude of the blade-pass tone against the rotor tone
    lpf_hz: float  # the chip's low-pass cutoff (0: none)
    internal_rate_hz: float  # sampled at this rate and decimated to the output rate (0: the output rate)
    gyro_range_rad_s: float  # full scale: readings clip here (0: no limit; +-2000 deg/s is 34.9)
    accel_range_m_s2: float  # (0: no limit; +-16 g is 156.9)


@dataclass(frozen=True)
class EscTelemetrySpec:
    """Rotor speeds as bidirectional DShot reports them, sent by the SITL with each sample (ESC_STATUS)."""

    enabled: bool
    rpm_noise: float  # standard deviation of a report, rpm
    delay_s: float  # how old a report is when it is sent
    motor_poles: int  # magnet poles: the report is an eRPM period as DShot encodes it; 0: the exact rpm


@dataclass(frozen=True)
class RotorSpec:
    """One output's rotor: PX4's CA_ROTORn_PX/PY/PZ and the sign of CA_ROTORn_KM (positive: CCW)."""

    position_m: Vec3  # body FRD from the centre of mass
    direction: str  # "ccw" or "cw", seen from above

    @property
    def yaw_sign(self) -> float:
        """+1 for a CCW rotor (its drag torque yaws the body +z, FRD), -1 for CW."""
        return 1.0 if self.direction == "ccw" else -1.0


@dataclass(frozen=True)
class Vehicle:
    """Rigid-body and rotor parameters of a quadrotor."""

    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    gravity_m_s2: float
    arm_length_m: float
    thrust_coef_n_s2: float
    torque_coef_m: float
    rotor_speed_max_rad_s: float
    rotor_inertia_kg_m2: float
    motor_time_constant_s: float
    drag_coef_n_s2_m2: float
    ground_effect: bool
    rotor_radius_m: float
    noise: SensorNoise
    motor: MotorSpec
    battery: BatterySpec
    imu: ImuSpec
    esc_telemetry: EscTelemetrySpec
    rotors: tuple[RotorSpec, ...] = ()  # per output index; () is PX4's quad-X of arm_length_m

    def __post_init__(self) -> None:
        self.layout  # noqa: B018 -- validates the layout now, naming what is wrong, not at the first allocation
        if self.rotor_thrust_max_n * 4 <= self.mass_kg * self.gravity_m_s2:
            raise ValueError(f"rotor limits: 4 x {self.rotor_thrust_max_n:.2f} N cannot lift {self.mass_kg} kg")
        # The motor limits the lag's acceleration against the rotor's inertia, and the pack's current is the
        # motors' torque over Kt: each needs the other's quantity.
        if self.motor.kv_rpm_v > 0.0 and not self.rotor_inertia_kg_m2 > 0.0:
            raise ValueError("motor: a torque limit needs the rotor's inertia, rotor_inertia_kg_m2 > 0")
        if self.battery.cells > 0 and not self.motor.kv_rpm_v > 0.0:
            raise ValueError("battery: a pack needs the motor's kv_rpm_v > 0 (its current is the motor torque over Kt)")

    @property
    def rotor_thrust_max_n(self) -> float:
        return self.thrust_coef_n_s2 * self.rotor_speed_max_rad_s ** 2

    @property
    def hover_thrust_n(self) -> float:
        return self.mass_kg * self.gravity_m_s2

    def rotor_positions_m(self) -> tuple[Vec3, ...]:
        """Body FRD positions of the rotors, by output index."""
        if not self.rotors:
            return quad_x_positions(self.arm_length_m)
        return tuple(r.position_m for r in self.rotors)

    def rotor_yaw_signs(self) -> tuple[float, ...]:
        """+1 for a CCW rotor (its drag torque yaws the body +z, FRD), -1 for CW, by output index."""
        if not self.rotors:
            return QUAD_X_YAW_SIGNS
        return tuple(r.yaw_sign for r in self.rotors)

    @cached_property
    def layout(self) -> RotorLayout:
        return layout_of(self.rotor_positions_m(), self.rotor_yaw_signs())

    def torque_bounds_nm(self) -> Vec3:
        """Largest torque each axis can get with the other two at zero (rotor limits)."""
        return self.layout.torque_bounds_nm(self.rotor_thrust_max_n, self.torque_coef_m)
