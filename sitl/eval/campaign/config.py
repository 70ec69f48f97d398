"""Monte Carlo campaign ranges and the randomisation of one run from its seed.

A campaign scenario is an ordinary scenario file plus an optional
``campaign:`` section (``CampaignRanges``); without the section the CLI
defaults below apply (the issue's: mass +-10 %, inertia +-20 %, rotor lag
15-50 ms, initial tilt +-0.5 deg, noise on; the vibration, noise, battery
and ESC-telemetry draws act on whatever the scenario's vehicle has). The
plant is randomised, the controller's model is not: it keeps the scenario's
nominal vehicle (its 25 ms rotor lag among it), so the spread is parametric
uncertainty the controller has to live with.

Everything a run draws comes from ``random.Random(run_seed)`` in a fixed
order (new draws are appended, so an older draw keeps its value for a seed),
and the same seed also seeds the sensor noise and each rotor's imbalance, so a run is replayed
from its seed alone (``python -m sitl campaign ... --replay SEED``). Run
seeds come from the campaign seed and the run index; the same index gets the
same seed for every controller, so ADRC and PID fly the same vehicles.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autopilot.config.schema import ConfigError, from_mapping, spec
from autopilot.config.yaml_files import read_document
from autopilot.core.frames import q_to_euler
from autopilot.core.vehicle import SensorNoise
from autopilot.params.vehicle_file import load_vehicle
from sitl.eval.scenario import Scenario, ScenarioFile, load_scenario, resolve_scenario
from sitl.paths import CONFIG

NOISY_VEHICLE = CONFIG / "vehicle_noisy.yaml"
Range = tuple[float, float]


@dataclass(frozen=True)
class CampaignRanges:
    """The ``campaign:`` section: uniform ranges [lo, hi] drawn per run (plant only)."""

    mass_scale: Range = spec((0.9, 1.1), lo=0.1, hi=10.0, doc="plant mass x U(lo, hi)")
    inertia_scale: Range = spec((0.8, 1.2), lo=0.1, hi=10.0, doc="plant J per axis x U(lo, hi); model nominal")
    thrust_coef_scale: Range = spec((0.95, 1.05), lo=0.1, hi=10.0, doc="plant rotor k_f x U(lo, hi)")
    motor_time_constant_s: Range = spec((0.015, 0.050), lo=0.0, hi=1.0, unit="s",
                                        doc="plant rotor lag; the controller models the nominal one")
    disturbance_amplitude_scale: Range = spec((0.0, 1.0), lo=-100.0, hi=100.0,
                                              doc="scenario disturbance amplitude x U(lo, hi)")
    disturbance_phase_s: Range = spec((0.0, 10.0 * math.pi), lo=0.0, hi=1e4, unit="s",
                                      doc="disturbance time shift xi(t + phase); 10 pi s = the eq 12 envelope period")
    tilt_deg: float = spec(0.5, lo=0.0, hi=30.0, unit="deg", doc="initial roll and pitch each U(-x, x): the "
                           "estimator's residual error after a settled hover")
    yaw_deg: float = spec(0.0, lo=0.0, hi=180.0, unit="deg",
                          doc="initial yaw U(-x, x); the estimator has no heading reference, so "
                          "a yaw offset shows up as attitude error vs q_d")
    noise_vehicle: str | None = spec(str(NOISY_VEHICLE), doc="plant sensor noise taken from this vehicle file "
                                     "(relative to the scenario); null = the scenario's own noise")
    vibration_scale: Range = spec((0.5, 2.0), lo=0.0, hi=10.0, doc="plant rotor-synchronous vibration (accel and "
                                  "gyro amplitudes) x U(lo, hi)")
    imbalance_spread: Range = spec((0.1, 0.5), lo=0.0, hi=1.0, doc="plant imu.imbalance_spread U(lo, hi); each "
                                   "rotor's imbalance within it is drawn by the plant from the run's seed")
    noise_scale: Range = spec((0.5, 2.0), lo=0.0, hi=10.0, doc="every sensor noise and bias-walk level x U(lo, hi)")
    battery_charge: Range = spec((0.3, 1.0), lo=0.0, hi=1.0, doc="plant battery.charge_start U(lo, hi): from a "
                                 "full pack to one a pilot would land on")
    esc_telemetry_probability: float = spec(0.5, lo=0.0, hi=1.0, doc="chance a run's ESC telemetry is on")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple) and not value[0] <= value[1]:
                raise ConfigError(f"{f.name}: lower bound {value[0]} is above the upper bound {value[1]}")


@dataclass(frozen=True)
class CampaignScenario:
    scenario: Scenario  # nominal: plant = model = the scenario's vehicles
    ranges: CampaignRanges
    noise: SensorNoise  # what the randomised plant's sensors use
    fingerprint: str  # changes when the scenario file or the ranges change: old results are not reused


def _scenario_from_mapping(path: Path, data: dict[str, Any]) -> Scenario:
    # The file's sections besides campaign: validated as any scenario file (unknown keys fail,
    # naming the file and key), then resolved by sitl/eval/scenario.py itself.
    try:
        sf = from_mapping(ScenarioFile, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return resolve_scenario(path, sf)


def load_campaign(path: str | Path) -> CampaignScenario:
    """A scenario file with an optional ``campaign:`` section (defaults when absent)."""
    path = Path(path)
    data = read_document(path) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping")
    section = data.pop("campaign", None)
    try:
        ranges = from_mapping(CampaignRanges, section or {}, "campaign")
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    scn = load_scenario(path) if section is None else _scenario_from_mapping(path, data)
    noise = scn.vehicle.noise
    if ranges.noise_vehicle is not None:
        noise_file = (path.parent / ranges.noise_vehicle).resolve()
        if not noise_file.is_file():
            raise ConfigError(f"{path}: campaign.noise_vehicle: file not found: {noise_file}")
        noise = load_vehicle(noise_file).noise
    return CampaignScenario(scn, ranges, noise, fingerprint(scn, ranges, noise))


def fingerprint(scn: Scenario, ranges: CampaignRanges, noise: SensorNoise) -> str:
    """A digest of everything that decides a run's outcome (parsed values, so comments do not count)."""
    parts: dict[str, Any] = {"spec": scn.spec, "vehicle": scn.vehicle, "model": scn.model, "controller": scn.controller,
             "ranges": dataclasses.replace(ranges, noise_vehicle=None), "noise": noise}  # the levels, not the path
    text = json.dumps({k: dataclasses.asdict(v) for k, v in parts.items()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_seed(campaign_seed: int, index: int) -> int:
    """The seed of run ``index``: independent streams per index, the same for every controller."""
    return random.Random(f"adrc-campaign:{campaign_seed}:{index}").randrange(2**31)


def _u(rng: random.Random, r: Range) -> float:
    return r[0] + (r[1] - r[0]) * rng.random()


def randomise(cs: CampaignScenario, seed: int) -> tuple[Scenario, dict[str, float]]:
    """The scenario of one run: plant drawn from the ranges, controller model nominal."""
    rng = random.Random(seed)
    r = cs.ranges
    scn = cs.scenario
    sf = scn.spec
    nominal = scn.vehicle
    mass = nominal.mass_kg * _u(rng, r.mass_scale)
    jx, jy, jz = (j * _u(rng, r.inertia_scale) for j in nominal.inertia_kg_m2)
    inertia = (jx, jy, jz)
    k_f = nominal.thrust_coef_n_s2 * _u(rng, r.thrust_coef_scale)
    tau_m = _u(rng, r.motor_time_constant_s) if sf.motor_lag else 0.0
    amp = sf.disturbance.amplitude * _u(rng, r.disturbance_amplitude_scale)
    phase = _u(rng, r.disturbance_phase_s)
    roll, pitch = (rng.uniform(-r.tilt_deg, r.tilt_deg) for _ in range(2))
    yaw = rng.uniform(-r.yaw_deg, r.yaw_deg)
    vibration = _u(rng, r.vibration_scale)
    spread = _u(rng, r.imbalance_spread)
    noise_scale = _u(rng, r.noise_scale)
    charge = _u(rng, r.battery_charge)
    telemetry = rng.random() < r.esc_telemetry_probability
    imu = dataclasses.replace(nominal.imu, vibration_accel_m_s2=nominal.imu.vibration_accel_m_s2 * vibration,
                              vibration_gyro_rad_s=nominal.imu.vibration_gyro_rad_s * vibration,
                              imbalance_spread=spread)
    noise = SensorNoise(*(level * noise_scale for level in dataclasses.astuple(cs.noise)))
    plant = dataclasses.replace(nominal, mass_kg=mass, inertia_kg_m2=inertia, thrust_coef_n_s2=k_f,
                                motor_time_constant_s=tau_m, noise=noise, imu=imu,
                                battery=dataclasses.replace(nominal.battery, charge_start=charge),
                                esc_telemetry=dataclasses.replace(nominal.esc_telemetry, enabled=telemetry))
    r0, p0, y0 = (math.degrees(a) for a in q_to_euler(sf.start.q()))
    start = dataclasses.replace(sf.start, attitude_deg=(r0 + roll, p0 + pitch, _wrap_deg(y0 + yaw)))
    spec_ = dataclasses.replace(sf, start=start, disturbance=dataclasses.replace(sf.disturbance, amplitude=amp))
    params = {"mass_kg": mass, "jxx": inertia[0], "jyy": inertia[1], "jzz": inertia[2], "thrust_coef_n_s2": k_f,
              "motor_time_constant_s": tau_m, "disturbance_amplitude": amp, "disturbance_phase_s": phase,
              "roll0_deg": roll, "pitch0_deg": pitch, "yaw0_deg": yaw, "vibration_scale": vibration,
              "imbalance_spread": spread, "noise_scale": noise_scale, "battery_charge": charge,
              "esc_telemetry": float(telemetry)}
    return dataclasses.replace(scn, spec=spec_, vehicle=plant), params


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0
