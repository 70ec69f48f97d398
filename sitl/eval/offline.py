"""In-process closed loop: plant + sensors + flight core at the control rate, no networking.

Zero-order hold of the motor command over each control period, optional
whole-sample command delay, physics sub-steps inside the plant. The loop
reproduces the paper's experiments (sec 4.1 disturbance, sec 4.2 flips)
and is what the over-UDP SITL does minus the sockets, so its numbers are the
floor the daemon is measured against. The plant is the served SITL's own
``SimPlant`` (sitl/plant/sim_plant.py, built by sitl/eval/scenario.py
``sim_plant``): the same start, delay, disturbance and true zeta, so the
record's zx..zz are the truth log's (rotor-acceleration reaction included).

``record=False`` is the campaign's lean path: the same loop, keeping only
the columns the metrics read (sitl.eval.metrics.METRIC_COLUMNS) in a list of
tuples instead of the full 48-column array, so the metrics are bit-identical
and ``OfflineResult.record`` comes back empty. ``disturbance_phase_s``
shifts the disturbance's time axis (xi(t + phase)), which is how a campaign
randomises its phase; 0 leaves it as the scenario says.

A scenario's ``link:`` (loss, delay, jitter, seeded) puts the sim link of
the daemon between plant and core, in simulated time
(sitl/plant/link_fates.py SimTimeLink, the lockstep SITL's model too): a lost
sample skips the core's step (the next one gets dt = the gap, as the daemon
computes it from the sample times), a lost answer leaves the plant holding
the previous command, a late one acts a step late. The link acts before the
scenario's ``delay_steps``, which are the plant's own.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from autopilot.core.flight_core import FlightCore, ImuInput, RefKind, Setpoint, ThrustKind
from autopilot.core.flip import ALTITUDE_AFTER_ROTATION_S, FlipPhase
from autopilot.core.flip_runner import FlipRunner, ff_preview_s
from autopilot.core.frames import q_from_euler, q_to_euler
from autopilot.params.build import build_core
from sitl.eval.metrics import METRIC_COLUMNS, Metrics, compute_metrics
from sitl.eval.record import COLUMNS
from sitl.eval.scenario import AXES, Scenario, sim_plant
from sitl.plant.esc_telemetry import RPM_PER_RAD_S, EscTelemetry
from sitl.plant.link_fates import SimLinkCounts, SimTimeLink


@dataclass(frozen=True)
class OfflineResult:
    scenario: str
    controller: str
    rate_hz: float
    metrics: Metrics
    record: np.ndarray  # rows of sitl.eval.record.COLUMNS; no rows when run with record=False
    link: SimLinkCounts | None = None  # what the scenario's impaired link did, if it has one


def make_core(scn: Scenario, controller: str) -> FlightCore:
    sf = scn.spec
    adrc = scn.controller.adrc
    lag = scn.model.motor_time_constant_s if (sf.motor_lag and sf.eso_motor_model) else 0.0
    cfg = dataclasses.replace(scn.controller, adrc=dataclasses.replace(
        adrc, motor_tau_s=lag, motor_delay_steps=sf.delay_steps if sf.eso_motor_model else 0))
    return build_core(controller, scn.model, cfg)


def run_offline(scn: Scenario, controller: str = "adrc", rate_hz: float | None = None,
                seed: int | None = None, *, record: bool = True, disturbance_phase_s: float = 0.0) -> OfflineResult:
    sf = scn.spec
    rate = rate_hz or scn.rate_hz
    dt = 1.0 / rate
    sim = sim_plant(scn, rate_hz=rate, seed=seed, disturbance_phase_s=disturbance_phase_s)
    n_steps = sim.n_steps
    core = make_core(scn, controller)
    q0 = sf.start.q()
    weight = scn.model.mass_kg * scn.model.gravity_m_s2
    yaw0 = q_to_euler(q0)[2]
    level = q_from_euler(0.0, 0.0, yaw0)
    z_hold = sim.state.pos_ned_m[2]
    sp = Setpoint(ref=RefKind.ATTITUDE, q_target=level, thrust=ThrustKind.ALTITUDE, z_sp_m=z_hold,
                  clear_of_ground=sf.start.airborne)
    man = sf.maneuver
    runner: FlipRunner | None = None
    flip_spec = man.flip_spec() if man.kind == "flip" else None
    held = sim.first_command  # what the plant holds until the first answer: hover when airborne, else off
    core.reset_motors(held)
    rows = np.empty((n_steps if record else 0, len(COLUMNS)))
    lean: list[tuple[float, ...]] = []
    dist = sf.disturbance
    inertia = scn.vehicle.inertia_kg_m2
    first = True
    rate_ctrl = core.controller
    link = SimTimeLink(sf.link.impairment(), dt) if sf.link.active else None
    esc_spec = sim.model.vehicle.esc_telemetry
    # The served SITL's reports (sitl/server/serve.py send_sample), from the plant's seed.
    esc = EscTelemetry(esc_spec, sim.seed) if esc_spec.enabled else None
    rad_per_rpm = 1.0 / RPM_PER_RAD_S
    k_last = -1  # the last step whose sample reached the core
    out = None
    phase = -1
    for k in range(n_steps):
        t = k * dt
        state = sim.state
        imu = sim.sample()
        rotors = None
        if esc is not None:
            esc.record(t, state.rotor_speed_rad_s)
            r1, r2, r3, r4 = esc.report(t)
            rotors = (r1 * rad_per_rpm, r2 * rad_per_rpm, r3 * rad_per_rpm, r4 * rad_per_rpm)
        reached = link is None or link.sample_reaches_controller(k)
        if reached or out is None:  # (a lost first sample is still read, so there is a state to record: unanswered)
            if first:
                core.estimator.update(imu.gyro_rad_s, imu.accel_m_s2, imu.baro_alt_m, dt)
                if sf.start.airborne:
                    # A vehicle found hovering aligned its estimate on the ground and has flown since: a
                    # thrust-only accelerometer cannot tell its tilt in the air (autopilot/core/estimator.py).
                    core.estimator.reset_attitude(state.q)
                core.reanchor(reset_controller=True)
                first = False
            dt_core = dt if k_last < 0 else (k - k_last) * dt
            k_last = k
            if flip_spec is not None and runner is None and t >= man.start_s - 1e-9:
                runner = FlipRunner(flip_spec, core.estimator.z_m, core.estimator.q, weight,
                                    ff_preview_s(scn.controller.flip_ff_preview_s, core.modelled_lag_s))
            phase = runner.setpoint(sp) if runner is not None else -1
            out = core.step(ImuInput(imu.gyro_rad_s, imu.accel_m_s2, imu.baro_alt_m, rotors), sp, dt_core)
            if runner is not None:
                runner.advance(dt_core)
            if link is not None:
                if reached:
                    link.answer(out.motor_cmd)
            else:
                held = out.motor_cmd
        if link is not None:
            held = link.acting(k, held)  # type: ignore[assignment]
        sim.advance(held)  # the scenario's delay_steps act inside, after the link: they are the plant's own
        zeta = sim.last_zeta_nm  # at ``state``, as the served plant's truth log has it
        w_hat = rate_ctrl.rate_hat_rad_s  # the observer's; without one (PID), the gyro
        if w_hat is None:
            w_hat = core.estimator.last_gyro_rad_s
        if record:
            rows[k] = (t, *state.rate_rad_s, *out.rate_d_rad_s, *state.q, *out.q_d, *out.q_est,
                       *zeta, *out.zeta_hat_nm, *w_hat, *out.torque_cmd_nm, *out.allocation.torque_nm,
                       *out.motor_cmd, *state.pos_ned_m, *state.vel_ned_m_s, out.z_m, out.vz_m_s,
                       out.allocation.thrust_n, float(phase))
        else:  # the order of sitl.eval.metrics.METRIC_COLUMNS
            lean.append((t, *state.rate_rad_s, *out.rate_d_rad_s, *state.q, *out.q_d, state.pos_ned_m[2],
                         *out.torque_cmd_nm, *w_hat, *zeta, *out.zeta_hat_nm))
    axis = AXES[man.axis] if man.kind == "flip" else AXES.get(dist.axis, 1)
    if flip_spec is not None:
        times = flip_spec.times_s()
        t0 = man.start_s
        window = (t0 + times[1], t0 + times[4])
        t_end = t0 + times[4]
        t_start = t0
        altitude_window = (t0 + times[1], t_end + ALTITUDE_AFTER_ROTATION_S)  # from the rotation's start
    else:
        window = (0.0, sf.duration_s)
        t_end = sf.duration_s
        t_start = 0.0
        altitude_window = window
    if record:
        table, columns = rows, None
    else:
        table = np.array(lean, dtype=float).reshape(-1, len(METRIC_COLUMNS))
        columns = {name: i for i, name in enumerate(METRIC_COLUMNS)}
    metrics = compute_metrics(table, window_s=window, t_end_s=t_end, settle_s=man.settle_s, t_start_s=t_start,
                              altitude_window_s=altitude_window, axis=axis, inertia_axis_kg_m2=inertia[axis],
                              units=dist.units, torque_bound_nm=scn.model.torque_bounds_nm(), dt_s=dt,
                              columns=columns)
    return OfflineResult(sf.name, controller, rate, metrics, rows, link.counts if link is not None else None)


def phase_name(value: float) -> str:
    return "-" if value < 0 or not math.isfinite(value) else FlipPhase(int(value)).name
