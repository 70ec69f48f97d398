"""In-process costs: controller step, plant step, closed loop; floors: a bare pymavlink pack."""

from __future__ import annotations

import dataclasses
import statistics
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from autopilot.core.flight_core import ImuInput, RefKind, Setpoint, ThrustKind
from autopilot.core.flip import DOUBLE_FLIP
from autopilot.core.flip_runner import FlipRunner
from autopilot.core.vehicle import BatterySpec, ImuSpec, MotorSpec, Vehicle
from autopilot.params.vehicle_file import default_vehicle, load_vehicle
from sitl.eval.offline import make_core, run_offline
from sitl.eval.scenario import load_scenario
from sitl.paths import CONFIG, SCENARIOS
from sitl.plant import dynamics as plant
from sitl.plant import rotors
from sitl.plant.imu import chip_active
from sitl.plant.sensors import SensorModel
from sitl.plant.state import model_for

FLIP = SCENARIOS / "double_flip_no_lag.yaml"
LAG_FLIP = SCENARIOS / "paper_double_flip.yaml"  # the paper's flip with its 25 ms rotor lag
# A 2212-class motor (Kv 920, 20 A) and a 4S 3 Ah pack at 90 %, 25 mOhm: the plant's motor and battery on
# (sitl/plant/motor.py, battery.py), as issue 12 proposes them for config/vehicle.yaml.
MOTOR_2212 = MotorSpec(kv_rpm_v=920.0, current_max_a=20.0, no_load_current_a=0.5, esc_brake=False)
PACK_4S = BatterySpec(cells=4, capacity_ah=3.0, internal_resistance_ohm=0.025, charge_start=0.9)
# An ICM-42688-class chip on the 1 kg, 10-inch frame (issue 12): 8 kHz internal, 258 Hz anti-alias filter,
# hover vibration ~10 m/s^2 RMS in-plane; used when config/vehicle.yaml has no IMU model of its own.
REALISTIC_IMU = ImuSpec(vibration_accel_m_s2=7.0, vibration_gyro_rad_s=0.06, imbalance_spread=0.3, blades=2,
                        blade_pass_ratio=0.5, lpf_hz=258.0, internal_rate_hz=8000.0, gyro_range_rad_s=34.9066,
                        accel_range_m_s2=156.9064)


@dataclass(frozen=True)
class Row:
    name: str
    median: float
    p99: float
    unit: str
    target: str = ""
    floor: str = ""  # e.g. "x 2.3 of a pymavlink pack"


def _pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * len(s)))]


def time_calls(fn, n: int) -> list[float]:  # type: ignore[no-untyped-def]
    out = []
    pc = time.perf_counter_ns
    for _ in range(n):
        t0 = pc()
        fn()
        out.append((pc() - t0) / 1000.0)
    return out


def bench_pack(n: int) -> list[float]:
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mavlink.MAVLink_hil_actuator_controls_message(123456, [0.5] * 16, 129, 1)
    return time_calls(lambda: msg.pack(mav), n)


def bench_controller(n: int) -> list[float]:
    """FlightCore.step through a whole flip: estimator + reference + ESO + law + allocator + motor model."""
    scn = load_scenario(SCENARIOS / "paper_double_flip.yaml")
    core = make_core(scn, "adrc")
    dt = 1.0 / scn.rate_hz
    imu = ImuInput((0.0, 0.0, 0.0), (0.0, 0.0, -9.81), 10.0)
    core.estimator.update(imu.gyro_rad_s, imu.accel_m_s2, imu.baro_alt_m, dt)
    core.reanchor(reset_controller=True)
    sp = Setpoint(ref=RefKind.ATTITUDE, thrust=ThrustKind.ALTITUDE, z_sp_m=-10.0)
    runner = FlipRunner(DOUBLE_FLIP, -10.0, core.estimator.q, 10.13)
    samples: list[float] = []
    pc = time.perf_counter_ns
    k = 0
    while len(samples) < n:
        if k % 1000 == 0:
            runner = FlipRunner(DOUBLE_FLIP, -10.0, core.estimator.q, 10.13)
        runner.setpoint(sp)
        w = sp.rate_rad_s
        imu = ImuInput((w[0], w[1], w[2]), (0.0, 0.0, -9.81), 10.0)
        t0 = pc()
        core.step(imu, sp, dt)
        samples.append((pc() - t0) / 1000.0)
        runner.advance(dt)
        k += 1
    return samples


def bench_plant(n: int) -> list[float]:
    v = load_vehicle(CONFIG / "vehicle.yaml")
    s = plant.hover_state(v, 10.0)
    u = rotors.hover_command(v)
    cmd = (u, u * 1.01, u, u * 0.99)
    out = []
    pc = time.perf_counter_ns
    for _ in range(n):
        t0 = pc()
        s = plant.step(v, s, cmd, (0.0, 0.0, 0.0), 0.002, 4)
        out.append((pc() - t0) / 1000.0)
    return out


def bench_closed_loop(reps: int) -> list[float]:
    """Steps per second of the in-process loop (plant 4 sub-steps + sensors + core + record) at 500 Hz."""
    scn = load_scenario(FLIP)
    rates = []
    for _ in range(reps):
        t0 = time.perf_counter()
        res = run_offline(scn, "adrc")
        rates.append(len(res.record) / (time.perf_counter() - t0))
    return rates


def bench_closed_loop_motor(reps: int) -> tuple[list[float], list[float]]:
    """us per step of the in-process loop on the paper's lagged double flip: (idealised rotors, the same
    vehicle with the motor and pack on), the two runs interleaved so that the machine's load hits both."""
    scn = load_scenario(LAG_FLIP)
    real = dataclasses.replace(scn, vehicle=dataclasses.replace(scn.vehicle, motor=MOTOR_2212, battery=PACK_4S))
    ideal_us: list[float] = []
    real_us: list[float] = []
    for _ in range(reps):
        for s, out in ((scn, ideal_us), (real, real_us)):
            t0 = time.perf_counter()
            res = run_offline(s, "adrc")
            out.append((time.perf_counter() - t0) / len(res.record) * 1e6)
    return ideal_us, real_us


def realistic_imu(v: Vehicle) -> Vehicle:
    """``v`` with its own IMU model if it has one, else with REALISTIC_IMU."""
    return v if chip_active(v.imu) else dataclasses.replace(v, imu=REALISTIC_IMU)


def bench_sensors(n: int, vehicle: Vehicle) -> list[float]:
    """One sensor sample at 500 Hz in a hover with four slightly different rotor speeds."""
    s = dataclasses.replace(plant.hover_state(vehicle, 10.0), rotor_speed_rad_s=(560.0, 565.0, 558.0, 567.0))
    sensors = SensorModel(vehicle.noise, 1)
    m = model_for(vehicle)
    return time_calls(lambda: sensors.sample(m, s, 0.002), n)


def sensor_rows(n: int, loop_reps: int, ideal_loop: float) -> list[Row]:
    """The sensor sample with and without the IMU chip, and the closed loop (FLIP) with it."""
    v = load_vehicle(CONFIG / "vehicle.yaml")
    real = realistic_imu(v)
    ideal_imu = dataclasses.replace(v, imu=default_vehicle().imu)
    ideal, chip = bench_sensors(n, ideal_imu), bench_sensors(n, real)
    scn = load_scenario(FLIP)
    scn_real = dataclasses.replace(scn, vehicle=realistic_imu(scn.vehicle))
    loop = []
    for _ in range(loop_reps):
        t0 = time.perf_counter()
        res = run_offline(scn_real, "adrc")
        loop.append(len(res.record) / (time.perf_counter() - t0))
    im, cm = statistics.median(ideal), statistics.median(chip)
    lm = statistics.median(loop)
    return [
        Row("sensor sample, idealised IMU", im, _pct(ideal, 0.99), "us"),
        Row("sensor sample, IMU chip (8 kHz, LPF, vibration)", cm, _pct(chip, 0.99), "us", "",
            f"x {cm / im:.1f} idealised, +{cm - im:.1f} us"),
        Row("closed loop in-process, IMU chip", lm, min(loop), "steps/s", "",
            f"{100.0 * (1.0 / lm - 1.0 / ideal_loop) * ideal_loop:+.0f} % per step vs idealised"),
    ]


def run(quick: bool = False) -> list[Row]:
    n = 5000 if quick else 40000
    pack = bench_pack(n)
    pack_med = statistics.median(pack)
    ctrl = bench_controller(n)
    pl = bench_plant(n // 2)
    loop = bench_closed_loop(2 if quick else 6)
    ideal_us, real_us = bench_closed_loop_motor(3 if quick else 6)
    ratio = statistics.median(real_us) / statistics.median(ideal_us)
    return [
        Row("pymavlink pack HIL_ACTUATOR_CONTROLS (floor)", pack_med, _pct(pack, 0.99), "us"),
        Row("controller step (est+ref+ESO+law+alloc+motors)", statistics.median(ctrl), _pct(ctrl, 0.99), "us",
            "<= 15 us median", f"x {statistics.median(ctrl) / pack_med:.1f} pack"),
        Row("plant step (RK4, 4 sub-steps)", statistics.median(pl), _pct(pl, 0.99), "us", "",
            f"x {statistics.median(pl) / pack_med:.1f} pack"),
        Row("closed loop in-process, 500 Hz", statistics.median(loop), min(loop), "steps/s",
            ">= 10,000 steps/s", f"{statistics.median(loop) / 500:.0f}x real time"),
        Row("closed loop, lagged flip, motor + battery on", statistics.median(real_us), max(real_us), "us/step",
            "<= 1.40 x ideal", f"x {ratio:.2f} ideal ({statistics.median(ideal_us):.1f} us/step)"),
        *sensor_rows(n // 2, 2 if quick else 6, statistics.median(loop)),
    ]


def format_rows(rows: list[Row]) -> str:
    lines = [f"{'benchmark':<48} {'median':>10} {'p99/worst':>10} {'unit':<8} {'target':<18} vs floor",
             "-" * 112]
    for r in rows:
        lines.append(f"{r.name:<48} {r.median:>10.1f} {r.p99:>10.1f} {r.unit:<8} {r.target:<18} {r.floor}")
    lines.append("(steps/s rows: the 'p99/worst' column is the slowest repetition)")
    return "\n".join(lines)
