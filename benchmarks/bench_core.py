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
from autopilot.core.vehicle import Vehicle
from autopilot.params.vehicle_file import load_vehicle
from sitl.eval.offline import make_core, run_offline
from sitl.eval.scenario import load_scenario
from sitl.paths import CONFIG, SCENARIOS
from sitl.plant import dynamics as plant
from sitl.plant import rotors
from sitl.plant.sensors import SensorModel
from sitl.plant.state import model_for

FLIP = SCENARIOS / "double_flip_no_lag.yaml"
# The paper's lagged double flip on each profile: config/vehicle_ideal.yaml and config/vehicle.yaml (motor
# torque limit, braking ESC, battery sag, IMU chip with vibration, ESC telemetry). Issue 12: at most +40 %.
PROFILE_FLIPS = (("ideal", SCENARIOS / "paper_double_flip.yaml"),
                 ("realistic", SCENARIOS / "paper_double_flip_realistic.yaml"))
IDEAL_VEHICLE = CONFIG / "vehicle_ideal.yaml"
REAL_VEHICLE = CONFIG / "vehicle.yaml"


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


def bench_controller(n: int, realistic: bool = False) -> list[float]:
    """FlightCore.step through a whole flip: estimator + reference + ESO + law + allocator + motor model.

    ``realistic``: the realistic profile's controller (config/controller.yaml: the gyro low-pass, the rotor-speed
    notches, the motor torque limits) fed rotor speeds with every sample, as ESC telemetry gives them (the last
    command's, a stand-in: the cost is the same); else the idealised vehicle's (config/controller_ideal.yaml).
    """
    scn = load_scenario(SCENARIOS / ("paper_double_flip_realistic.yaml" if realistic else "paper_double_flip.yaml"))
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
    w_max = scn.model.rotor_speed_max_rad_s
    cmd = (0.5, 0.5, 0.5, 0.5)
    while len(samples) < n:
        if k % 1000 == 0:
            runner = FlipRunner(DOUBLE_FLIP, -10.0, core.estimator.q, 10.13)
        runner.setpoint(sp)
        w = sp.rate_rad_s
        rotors = None
        if realistic:
            u = cmd
            rotors = (u[0] * w_max, u[1] * w_max, u[2] * w_max, u[3] * w_max)
        imu = ImuInput((w[0], w[1], w[2]), (0.0, 0.0, -9.81), 10.0, rotors)
        t0 = pc()
        cmd = core.step(imu, sp, dt).motor_cmd
        samples.append((pc() - t0) / 1000.0)
        runner.advance(dt)
        k += 1
    return samples


def bench_plant(n: int, vehicle_file=IDEAL_VEHICLE) -> list[float]:  # type: ignore[no-untyped-def]
    v = load_vehicle(vehicle_file)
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


def bench_profiles(reps: int, controller: str) -> dict[str, list[float]]:
    """us per step of the in-process loop (plant, sensors, core, record) on PROFILE_FLIPS, flown by
    ``controller``; the profiles interleaved, so that whatever else the machine does hits both, and the
    ratio of each back-to-back pair under "ratio" (a VM's speed drifts between pairs more than within)."""
    scns = [(name, load_scenario(path)) for name, path in PROFILE_FLIPS]
    out: dict[str, list[float]] = {name: [] for name, _ in scns}
    out["ratio"] = []
    for _ in range(reps):
        for name, scn in scns:
            t0 = time.perf_counter()
            res = run_offline(scn, controller)
            out[name].append((time.perf_counter() - t0) / len(res.record) * 1e6)
        out["ratio"].append(out["realistic"][-1] / out["ideal"][-1])
    return out


def bench_sensors(n: int, vehicle: Vehicle) -> list[float]:
    """One sensor sample at 500 Hz in a hover with four slightly different rotor speeds."""
    s = dataclasses.replace(plant.hover_state(vehicle, 10.0), rotor_speed_rad_s=(560.0, 565.0, 558.0, 567.0))
    sensors = SensorModel(vehicle.noise, 1)
    m = model_for(vehicle)
    return time_calls(lambda: sensors.sample(m, s, 0.002), n)


def profile_rows(n: int, reps: int, pack_med: float) -> list[Row]:
    """The plant step, the sensor sample and the closed loop on both profiles."""
    ideal_v, real_v = load_vehicle(IDEAL_VEHICLE), load_vehicle(REAL_VEHICLE)
    pl_real = bench_plant(n, REAL_VEHICLE)
    s_ideal, s_real = bench_sensors(n, ideal_v), bench_sensors(n, real_v)
    im, cm = statistics.median(s_ideal), statistics.median(s_real)
    rows = [
        Row("plant step, realistic (motor, battery)", statistics.median(pl_real), _pct(pl_real, 0.99), "us", "",
            f"x {statistics.median(pl_real) / pack_med:.1f} pack"),
        Row("sensor sample, ideal IMU", im, _pct(s_ideal, 0.99), "us"),
        Row("sensor sample, realistic IMU chip + noise", cm, _pct(s_real, 0.99), "us", "",
            f"x {cm / im:.1f} ideal, +{cm - im:.1f} us"),
    ]
    for controller in ("adrc", "pid"):
        loop = bench_profiles(reps, controller)
        li, lr = statistics.median(loop["ideal"]), statistics.median(loop["realistic"])
        rows += [Row(f"closed loop, paper flip, ideal, {controller}", li, max(loop["ideal"]), "us/step"),
                 Row(f"closed loop, paper flip, realistic, {controller}", lr, max(loop["realistic"]), "us/step",
                     "<= 1.40 x ideal", f"x {statistics.median(loop['ratio']):.2f} ideal (paired median)")]
    return rows


def run(quick: bool = False) -> list[Row]:
    n = 5000 if quick else 40000
    pack = bench_pack(n)
    pack_med = statistics.median(pack)
    ctrl = bench_controller(n)
    real = bench_controller(n, realistic=True)
    pl = bench_plant(n // 2)
    loop = bench_closed_loop(2 if quick else 6)
    return [
        Row("pymavlink pack HIL_ACTUATOR_CONTROLS (floor)", pack_med, _pct(pack, 0.99), "us"),
        Row("controller step (est+ref+ESO+law+alloc+motors)", statistics.median(ctrl), _pct(ctrl, 0.99), "us",
            "<= 15 us median", f"x {statistics.median(ctrl) / pack_med:.1f} pack"),
        Row("controller step, gyro filters + rotor speeds", statistics.median(real), _pct(real, 0.99), "us",
            "<= 1.25 x above", f"x {statistics.median(real) / statistics.median(ctrl):.2f} above"),
        Row("plant step (RK4, 4 sub-steps), ideal", statistics.median(pl), _pct(pl, 0.99), "us", "",
            f"x {statistics.median(pl) / pack_med:.1f} pack"),
        Row("closed loop in-process, 500 Hz", statistics.median(loop), min(loop), "steps/s",
            ">= 10,000 steps/s", f"{statistics.median(loop) / 500:.0f}x real time"),
        *profile_rows(n // 2, 3 if quick else 8, pack_med),
    ]


def format_rows(rows: list[Row]) -> str:
    lines = [f"{'benchmark':<48} {'median':>10} {'p99/worst':>10} {'unit':<8} {'target':<18} vs floor",
             "-" * 112]
    for r in rows:
        lines.append(f"{r.name:<48} {r.median:>10.1f} {r.p99:>10.1f} {r.unit:<8} {r.target:<18} {r.floor}")
    lines.append("(steps/s rows: the 'p99/worst' column is the slowest repetition)")
    return "\n".join(lines)
