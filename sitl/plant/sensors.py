"""Simulated IMU, magnetometer and barometer read from the plant's true state.

Owns sensor noise and bias only: pure except for its own seeded RNG, so a run
is reproducible for a seed. Truth comes from sitl/plant/dynamics.py (the accelerometer
reads the specific force, body FRD); noise figures come from
``Vehicle.noise`` (autopilot/core/vehicle.py SensorNoise):

- gyro and accelerometer: truth + bias + white noise (std per sample); each
  bias is a random walk, bias += walk * sqrt(dt) * N(0, 1), starting at 0;
- barometer: ISA pressure from the altitude plus white noise expressed in
  metres (noise is specified as altitude, the way baro datasheets quote it);
- magnetometer: a fixed Earth field rotated into the body frame, noiseless
  (SensorNoise has no magnetometer term);
- the IMU chip (``Vehicle.imu``, sitl/plant/imu.py): rotor vibration, the
  chip's low-pass at its internal rate and decimation act on the truth
  before the bias and noise are added, range clipping on the sum. The chip
  is built at the first sample from the vehicle it is given; with the
  all-off ``ImuSpec`` there is none and the readings are the truth plus
  noise exactly as without it. Its randomness is its own stream.

The draws come from numpy's PCG64 in batches (``Normals``), turned into
plain floats, so no np.float64 leaks into the tuples and message packing
downstream. Zero noise draws nothing and returns the truth exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.core.atmosphere import isa_pressure_hpa, isa_temperature_c
from autopilot.core.frames import Vec3, q_rotate_inv
from autopilot.core.vehicle import SensorNoise, Vehicle
from sitl.plant.dynamics import specific_force_body_m_s2
from sitl.plant.imu import ImuChip, chip_active
from sitl.plant.state import PlantModel, PlantState, model_for

# A mid-latitude Earth field (about Europe), NED, gauss: 0.47 G at ~63 deg inclination.
EARTH_FIELD_NED_GAUSS: Vec3 = (0.21, 0.0, 0.42)
# Altitude AMSL of the NED origin (the home point): what the barometer adds to the height above it. The
# served plant's HIL_STATE_QUATERNION places its home (sitl/server/hil_messages.py) at this altitude too.
HOME_ALT_AMSL_M = 0.0


@dataclass(frozen=True, slots=True)
class ImuSample:
    """One sensor sample (the content of a HIL_SENSOR message), body FRD, SI units."""

    gyro_rad_s: Vec3
    accel_m_s2: Vec3  # specific force: (0, 0, -g) when level and still
    mag_gauss: Vec3
    pressure_hpa: float
    baro_alt_m: float  # AMSL, with baro noise; consistent with pressure_hpa
    temperature_c: float


class Normals:
    """Standard normal draws for one sensor model, seeded: numpy's PCG64 in batches of ``BATCH``, kept as
    a list of plain floats (no np.float64 leaks into the readings or the messages packed from them).
    A draw costs ~0.1 us against random.gauss's ~0.7 us; a 500 Hz sample with noise and bias walk takes
    13 of them."""

    BATCH = 4096

    __slots__ = ("_gen", "_buf", "_i")

    def __init__(self, seed: int) -> None:
        self._gen = np.random.Generator(np.random.PCG64(seed))
        self._buf: list[float] = []
        self._i = 0

    def three(self, std: float) -> Vec3:
        i = self._i
        buf = self._buf
        if i + 3 > len(buf):
            buf = self._buf = self._gen.standard_normal(self.BATCH).tolist()
            i = 0
        self._i = i + 3
        return (buf[i] * std, buf[i + 1] * std, buf[i + 2] * std)

    def one(self, std: float) -> float:
        i = self._i
        if i >= len(self._buf):
            self._buf = self._gen.standard_normal(self.BATCH).tolist()
            i = 0
        self._i = i + 1
        return self._buf[i] * std


class SensorModel:
    """Seeded noise and bias state for one simulated IMU + baro + mag."""

    def __init__(self, noise: SensorNoise, seed: int, home_alt_amsl_m: float = HOME_ALT_AMSL_M,
                 earth_field_ned_gauss: Vec3 = EARTH_FIELD_NED_GAUSS) -> None:
        self._noise = noise
        self._seed = seed
        self._normals = Normals(seed)
        self._vehicle: Vehicle | None = None  # the vehicle the chip was built for
        self._model: PlantModel | None = None  # and its plant model, last seen
        self._chip: ImuChip | None = None
        self._home_alt_m = float(home_alt_amsl_m)
        self._field = earth_field_ned_gauss
        self._gyro_bias = [0.0, 0.0, 0.0]
        self._accel_bias = [0.0, 0.0, 0.0]

    @property
    def gyro_bias_rad_s(self) -> Vec3:
        b = self._gyro_bias
        return (b[0], b[1], b[2])

    @property
    def accel_bias_m_s2(self) -> Vec3:
        b = self._accel_bias
        return (b[0], b[1], b[2])

    def _walk(self, bias: list[float], walk: float, dt_s: float) -> None:
        if walk > 0.0 and dt_s > 0.0:
            a, b, c = self._normals.three(walk * math.sqrt(dt_s))
            bias[0] += a
            bias[1] += b
            bias[2] += c

    def _noisy(self, truth: Vec3, bias: list[float], std: float) -> Vec3:
        if std > 0.0:
            a, b, c = self._normals.three(std)
            return (truth[0] + bias[0] + a, truth[1] + bias[1] + b, truth[2] + bias[2] + c)
        return (truth[0] + bias[0], truth[1] + bias[1], truth[2] + bias[2])

    @property
    def chip(self) -> ImuChip | None:
        """The IMU chip of the vehicle last sampled; None for the idealised one."""
        return self._chip

    def _chip_for(self, vehicle: Vehicle | PlantModel) -> ImuChip | None:
        m = model_for(vehicle)
        if m.vehicle is not self._vehicle:  # a new vehicle: its chip (a rebuilt model of the same one keeps it)
            self._vehicle = m.vehicle
            spec = m.vehicle.imu
            self._chip = ImuChip(spec, m, self._seed) if chip_active(spec) else None
        self._model = m
        return self._chip

    def sample(self, vehicle: Vehicle | PlantModel, state: PlantState, dt_s: float) -> ImuSample:
        """Sample the sensors at ``state``; ``dt_s`` since the previous sample drives the bias walks."""
        if not (0.0 <= dt_s < math.inf):
            raise ValueError(f"sensor dt_s must be finite and >= 0, got {dt_s!r}")
        n = self._noise
        # Fixed draw order (walks, then white noise) keeps a seed's stream stable.
        self._walk(self._gyro_bias, n.gyro_bias_walk_rad_s2, dt_s)
        self._walk(self._accel_bias, n.accel_bias_walk_m_s3, dt_s)
        gyro_t, accel_t = state.rate_rad_s, specific_force_body_m_s2(vehicle, state)
        chip = self._chip if vehicle is self._model else self._chip_for(vehicle)
        if chip is not None:
            gyro_t, accel_t = chip.measure(gyro_t, accel_t, state.rotor_speed_rad_s, dt_s)
        gyro = self._noisy(gyro_t, self._gyro_bias, n.gyro_noise_rad_s)
        accel = self._noisy(accel_t, self._accel_bias, n.accel_noise_m_s2)
        if chip is not None:
            gyro, accel = chip.clip(gyro, accel)
        alt = self._home_alt_m - state.pos_ned_m[2]
        baro_alt = alt + self._normals.one(n.baro_noise_m) if n.baro_noise_m > 0.0 else alt
        return ImuSample(
            gyro_rad_s=gyro,
            accel_m_s2=accel,
            mag_gauss=q_rotate_inv(state.q, self._field),
            pressure_hpa=isa_pressure_hpa(baro_alt),
            baro_alt_m=baro_alt,
            temperature_c=isa_temperature_c(alt),
        )
