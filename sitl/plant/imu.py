"""The IMU chip between the plant's truth and the sensor noise: vibration, low-pass, decimation, range.

``ImuChip`` turns the true body rate and specific force of one output
sample into what an ICM-42688-class chip hands out (``ImuSpec``,
autopilot/core/vehicle.py):

1. the rotor-synchronous vibration is added (sitl/plant/vibration.py);
2. the sum is low-passed at ``lpf_hz`` by a filter running at the internal
   rate (sitl/plant/imu_filter.py), and every n-th filtered sample is the
   output: n = round(``internal_rate_hz`` x dt), at least 1, so the
   internal rate is a whole multiple of the output rate (8 kHz at 500 Hz:
   n = 16). Without a filter the internal rate changes nothing (reading
   every n-th raw sample is sampling at the output rate), and a tone above
   the output Nyquist frequency folds onto its alias either way;
3. sitl/plant/sensors.py adds the bias and white noise (``SensorNoise``) as
   before, and ``clip`` holds the reading within the full scale
   (``gyro_range_rad_s``, ``accel_range_m_s2``), as the output register
   saturates. A peak clipped in the ADC before the filter is not modelled.

The filter starts at rest on the first sample's truth (the chip has been
running before the flight). Its own random stream, seeded from the plant's
seed and a name, gives the vibration's imbalance and phases, so the noise
stream of ``SensorNoise`` stays as it was. ``chip_active`` is False for the
all-off spec, and sitl/plant/sensors.py then skips the chip altogether:
the idealised IMU is bit-identical to the one before this module.
"""

from __future__ import annotations

import random

from autopilot.core.frames import Vec3
from autopilot.core.vehicle import ImuSpec
from sitl.plant.imu_filter import ChipLowPass, Lanes
from sitl.plant.state import PlantModel, Vec4
from sitl.plant.vibration import RotorVibration


def chip_active(spec: ImuSpec) -> bool:
    """Whether ``spec`` changes a reading at all (an internal rate alone does not)."""
    return (spec.vibration_accel_m_s2 > 0.0 or spec.vibration_gyro_rad_s > 0.0 or spec.lpf_hz > 0.0
            or spec.gyro_range_rad_s > 0.0 or spec.accel_range_m_s2 > 0.0)


def _clip3(v: Vec3, lim: float) -> Vec3:
    x, y, z = v
    return (lim if x > lim else -lim if x < -lim else x, lim if y > lim else -lim if y < -lim else y,
            lim if z > lim else -lim if z < -lim else z)


class ImuChip:
    """One chip's filter state, rotor phases and ranges for a plant ``model``, seeded by ``seed``."""

    def __init__(self, spec: ImuSpec, model: PlantModel, seed: int) -> None:
        self.spec = spec
        vibrates = spec.vibration_accel_m_s2 > 0.0 or spec.vibration_gyro_rad_s > 0.0
        self.vibration = (RotorVibration(spec, model, random.Random(f"imu-vibration/{seed}"))
                          if vibrates else None)
        self.gyro_max, self.accel_max = float(spec.gyro_range_rad_s), float(spec.accel_range_m_s2)
        self.lpf: ChipLowPass | None = None
        self.dt_s = 0.0
        self.h_s = 0.0  # internal sample period
        self.prev: Lanes | None = None  # the filter's input at the previous output sample
        self.last: Lanes | None = None  # its output there

    def _at_rate(self, dt_s: float) -> None:
        spec = self.spec
        n = max(1, round(spec.internal_rate_hz * dt_s)) if spec.internal_rate_hz > 0.0 else 1
        self.dt_s, self.h_s = dt_s, dt_s / n
        if spec.lpf_hz > 0.0:
            self.lpf = ChipLowPass(spec.lpf_hz, n / dt_s, n)
            self.prev = None  # (re)starts at rest on the next input

    @property
    def internal_rate_hz(self) -> float:
        """The rate the filter runs at (a whole multiple of the output rate); 0 before the first sample."""
        return 1.0 / self.h_s if self.h_s > 0.0 else 0.0

    def measure(self, gyro: Vec3, accel: Vec3, speeds: Vec4, dt_s: float) -> tuple[Vec3, Vec3]:
        """(gyro, accel) as the chip outputs them ``dt_s`` after its previous output, before noise."""
        if dt_s > 0.0 and dt_s != self.dt_s:
            self._at_rate(dt_s)
        y: Lanes = (complex(gyro[0], gyro[1]), complex(accel[0], accel[1]), complex(gyro[2], accel[2]))
        lpf = self.lpf
        if lpf is not None:
            if self.prev is None or self.last is None:
                lpf.settle(y)
                self.prev = self.last = y
            elif dt_s > 0.0:
                self.prev, self.last = y, lpf.run(self.prev, y)
            y = self.last
        vib = self.vibration
        if vib is not None:
            if vib.speeds is None:
                vib.speeds = speeds  # the first sample: the phases as drawn
            elif dt_s > 0.0:
                vib.advance(speeds, dt_s)
            y = vib.add(y, speeds, lpf, self.h_s)
        g, a, z = y
        return (g.real, g.imag, z.real), (a.real, a.imag, z.imag)

    def clip(self, gyro: Vec3, accel: Vec3) -> tuple[Vec3, Vec3]:
        """The readings held within the full scale (a range of 0 is no limit)."""
        if self.gyro_max > 0.0:
            gyro = _clip3(gyro, self.gyro_max)
        if self.accel_max > 0.0:
            accel = _clip3(accel, self.accel_max)
        return gyro, accel

