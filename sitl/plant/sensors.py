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
downstream. A vehicle with no noise at all draws nothing and returns the truth exactly.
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
    13 of them, taken in one call."""

    BATCH = 4096

    __slots__ = ("_gen", "_buf", "_i")

    def __init__(self, seed: int, stream: int = 0) -> None:
        # Stream 0 is the sensor noise's, as it always was; another stream is its own independent sequence.
        bits = np.random.PCG64(seed) if stream == 0 else np.random.PCG64(np.random.SeedSequence(seed,
                                                                                                 spawn_key=(stream,)))
        self._gen = np.random.Generator(bits)
        self._buf: list[float] = []
        self._i = 0

    def take(self, n: int) -> list[float]:
        """The next ``n`` standard normal draws (at most ``BATCH``)."""
        i = self._i
        buf = self._buf
        if i + n > len(buf):
            buf = self._buf = self._gen.standard_normal(self.BATCH).tolist()
            i = 0
        self._i = i + n
        return buf[i:i + n]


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
        # No noise at all (the idealised IMU): no draws, the readings the truth itself.
        self._quiet = not (noise.gyro_noise_rad_s > 0.0 or noise.gyro_bias_walk_rad_s2 > 0.0
                           or noise.accel_noise_m_s2 > 0.0 or noise.accel_bias_walk_m_s3 > 0.0
                           or noise.baro_noise_m > 0.0)

    @property
    def gyro_bias_rad_s(self) -> Vec3:
        b = self._gyro_bias
        return (b[0], b[1], b[2])

    @property
    def accel_bias_m_s2(self) -> Vec3:
        b = self._accel_bias
        return (b[0], b[1], b[2])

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
        gb, ab = self._gyro_bias, self._accel_bias
        gyro_t, accel_t = state.rate_rad_s, specific_force_body_m_s2(vehicle, state)
        chip = self._chip if vehicle is self._model else self._chip_for(vehicle)
        if chip is not None:
            gyro_t, accel_t = chip.measure(gyro_t, accel_t, state.rotor_speed_rad_s, dt_s)
        alt = self._home_alt_m - state.pos_ned_m[2]
        if self._quiet:
            gyro = (gyro_t[0] + gb[0], gyro_t[1] + gb[1], gyro_t[2] + gb[2])
            accel = (accel_t[0] + ab[0], accel_t[1] + ab[1], accel_t[2] + ab[2])
            baro_alt = alt
        else:
            # One fixed draw order whatever is zero (gyro walk, accel walk, gyro noise, accel noise, baro),
            # so a seed's stream does not depend on the noise settings; one call for all 13.
            z = self._normals.take(13)
            if dt_s > 0.0:
                root = math.sqrt(dt_s)
                wg, wa = n.gyro_bias_walk_rad_s2 * root, n.accel_bias_walk_m_s3 * root
                gb[0] += wg * z[0]
                gb[1] += wg * z[1]
                gb[2] += wg * z[2]
                ab[0] += wa * z[3]
                ab[1] += wa * z[4]
                ab[2] += wa * z[5]
            sg, sa = n.gyro_noise_rad_s, n.accel_noise_m_s2
            gyro = (gyro_t[0] + gb[0] + sg * z[6], gyro_t[1] + gb[1] + sg * z[7], gyro_t[2] + gb[2] + sg * z[8])
            accel = (accel_t[0] + ab[0] + sa * z[9], accel_t[1] + ab[1] + sa * z[10],
                     accel_t[2] + ab[2] + sa * z[11])
            baro_alt = alt + n.baro_noise_m * z[12]
        if chip is not None:
            gyro, accel = chip.clip(gyro, accel)
        return ImuSample(
            gyro_rad_s=gyro,
            accel_m_s2=accel,
            mag_gauss=q_rotate_inv(state.q, self._field),
            pressure_hpa=isa_pressure_hpa(baro_alt),
            baro_alt_m=baro_alt,
            temperature_c=isa_temperature_c(alt),
        )
