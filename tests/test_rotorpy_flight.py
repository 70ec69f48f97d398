"""The daemon flies RotorPy 3.0.0's PX4 bridge (a plant we did not write) over TCP, judged by RotorPy's truth.

PX4's SIH quad-X (``config/vehicle_px4_sih.yaml``), in lockstep at 250 Hz. The bridge has no barometer;
the plant program adds HIL_GPS at 10 Hz (``tests/rotorpy_plant.py --gps``) for the flights, and the plain
bridge, with no height source, is what the refusals are asked on.
"""

from __future__ import annotations

import json
from pathlib import Path

from pymavlink import mavutil

from rotorpy_helpers import Row, first, rotation_about_deg, rotorpy_run

M = mavutil.mavlink
ACCEPTED, DENIED = M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_DENIED
TAKEOFF_M = 3.0
HOVER_TOL_M = 0.3
HOVER_S = 10.0
SETTLE_S = 2.0  # after "takeoff done", before the hover is judged
# The flip sized for this vehicle: 10 rad/s after a 0.4 s ramp asks 25 rad/s^2 of its 68 (1.7 N m over
# 0.025 kg m^2), and its 1.03 s of rotation on 0.2 g would fall below 1 m after the default 0.5 s climb
# from 3 m (the flip fit check's estimate: -0.9 m): a 0.7 s climb (FLIP_ELEV_T) makes the estimate 3.0 m.
FLIP_W_MAX, FLIP_RAMP_S, FLIP_ELEV_T = 10.0, 0.4, 0.7
TOO_HARD_W_MAX, TOO_HARD_RAMP_S = 15.0, 0.1  # 150 rad/s^2: more than 70 % of the 68 the roll axis has
FLIP_TOL_DEG = 10.0
FLIP_LOW_M = 1.0
LAND_TO_DISARM_S = 10.0
GROUND_M = 0.01  # RotorPy clamps the vehicle to z = 0 on the ground
DROP_FROM_M = 2.0
CLIMB_TOL_M = 0.02
IDLE_FRAC = 0.25  # the collective the commands fall below when the throttle is cut
HOVER_FRAC = 9.81 / 20.0  # the collective, of full thrust, that hovers this vehicle
STABILIZED, AUTO, LOITER = 7, 4, 3  # PX4 custom main modes and AUTO's sub mode


def on_ground(r: Row) -> bool:
    return r.z <= GROUND_M


def collective_frac(r: Row) -> float:
    """The commanded collective as a fraction of full thrust (thrust goes with the command squared)."""
    return sum(u * u for u in r.u) / 4.0


def test_rotorpy_takes_off_hovers_flips_lands_and_disarms_on_the_ground(tmp_path: Path) -> None:
    """Take off to 3 m on GPS height, hover 10 s, refuse a flip past the roll axis's authority, fly the one
    sized for it, land: judged by RotorPy's state."""
    with rotorpy_run(tmp_path, gps=True, duration_s=80.0) as run:
        g = run.gcs
        assert g.arm().result == ACCEPTED, g.statustexts
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, TAKEOFF_M).result == ACCEPTED
        t_up = run.wait_text("takeoff done", 20.0)
        t_hover = t_up + SETTLE_S
        run.wait_sim(t_hover + HOVER_S)
        ack = g.command(M.MAV_CMD_USER_1, 0, 1, TOO_HARD_W_MAX, TOO_HARD_RAMP_S)
        assert ack.result == DENIED
        run.wait_text("Flip denied: needs 150 rad/s^2", 2.0, since=0)
        run.set_param("FLIP_ELEV_T", FLIP_ELEV_T)
        ack = g.command(M.MAV_CMD_USER_1, 0, 1, FLIP_W_MAX, FLIP_RAMP_S)
        assert ack.result == ACCEPTED, g.statustexts[-5:]
        t_flip = run.sim_time()
        run.wait_text("FLIP: complete", 15.0)
        t_flip_end = run.sim_time()
        run.wait_sim(t_flip_end + 2.0)
        assert g.command(M.MAV_CMD_NAV_LAND).result == ACCEPTED
        t_land = run.sim_time()
        g.recv("HEARTBEAT", timeout_s=120, cond=lambda m: m.get_srcComponent() == 1
               and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        run.wait_sim(run.sim_time() + 0.5)
        rows = run.truth()
    # The height was HIL_GPS's: the daemon took a fix every 0.1 s of the flight.
    fixes = json.loads((tmp_path / "daemon_logs" / "latency.json").read_text())["gps_fixes"]
    assert fixes >= 9 * rows[-1].t, fixes
    hover = [r for r in rows if t_hover <= r.t <= t_hover + HOVER_S]
    hover_err = max(abs(r.z - TAKEOFF_M) for r in hover)
    flip = [r for r in rows if t_flip - 0.1 <= r.t <= t_flip_end]
    turned = rotation_about_deg(flip, 0)
    lowest = min(r.z for r in rows if t_flip <= r.t <= t_land)
    touchdown = first(rows, on_ground, t_land)
    assert touchdown is not None, "never touched down"
    disarmed = first(rows, lambda r: not r.armed, t_land)
    assert disarmed is not None, "never disarmed"
    print(f"hover max |z - {TAKEOFF_M}| {hover_err:.3f} m over {hover[-1].t - hover[0].t:.1f} s; "
          f"flip {turned:.1f} deg, "
          f"lowest {lowest:.2f} m; touchdown t={touchdown.t:.2f} s, disarmed t={disarmed.t:.2f} s "
          f"({disarmed.t - touchdown.t:.2f} s later)")
    assert hover[-1].t - hover[0].t >= HOVER_S - 0.01
    assert hover_err <= HOVER_TOL_M
    assert abs(turned - 360.0) <= FLIP_TOL_DEG
    assert lowest >= FLIP_LOW_M
    assert disarmed.t - touchdown.t <= LAND_TO_DISARM_S
    # Never disarmed in the air: from the first armed step on, every disarmed step is on the ground.
    t_armed = first(rows, lambda r: r.armed).t
    assert all(on_ground(r) for r in rows if r.t >= t_armed and not r.armed)
    assert rows[-1].missed == 0  # lockstep held: every step flew the daemon's answer to its own sample


def test_rotorpy_dropped_from_2m_on_idle_motors_is_never_climbed_and_ends_disarmed_on_the_ground(
        tmp_path: Path) -> None:
    """Thrust cut at 2 m (STABILIZED, throttle stick 0): the vehicle falls on idle rotors. Free fall must not
    read as landed (no disarm in the air) nor the touchdown as flight (no climb), and once it rests the
    land detector lands it and COM_DISARM_LAND disarms it."""
    with rotorpy_run(tmp_path, gps=True, duration_s=40.0) as run:
        g = run.gcs
        assert g.arm().result == ACCEPTED, g.statustexts
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, DROP_FROM_M).result == ACCEPTED
        run.wait_text("takeoff done", 20.0)
        run.sticks = (0, 0, 0, 0)  # throttle 0: idle, streamed from here on (STABILIZED's stick-loss failsafe)
        run.wait_sim(run.sim_time() + 2.0)
        assert g.set_mode(STABILIZED).result == ACCEPTED
        t_cut = run.sim_time()
        run.wait_sim(t_cut + 7.0)  # ~0.7 s falling, 1 s to detect the landing, COM_DISARM_LAND 2 s
        rows = run.truth()
    # The drop starts when the commands go idle (the mode change lands between two ACK reads).
    idle = first(rows, lambda r: collective_frac(r) <= IDLE_FRAC, t_cut - 1.0)
    assert idle is not None, "the motors never went idle"
    after = [r for r in rows if r.t >= idle.t]
    touchdown = first(after, on_ground)
    assert touchdown is not None, "never touched down"
    # RotorPy's velocity is no judge on the ground (it clamps z, not an upward v), its height is: the most
    # the vehicle ever rose above the lowest point it had reached.
    low, climb = after[0].z, 0.0
    for r in after:
        low = min(low, r.z)
        climb = max(climb, r.z - low)
    collective = max(collective_frac(r) for r in after)
    disarmed = first(after, lambda r: not r.armed)
    assert disarmed is not None, f"never disarmed: {run.gcs.statustexts[-6:]}"
    print(f"dropped from {after[0].z:.2f} m: touchdown {touchdown.t - idle.t:.2f} s after the motors went idle, "
          f"rose at most {climb:.3f} m, largest collective {collective:.2f} of full (hover {HOVER_FRAC:.2f}), "
          f"disarmed {disarmed.t - touchdown.t:.2f} s after touchdown")
    assert after[0].z >= DROP_FROM_M - 0.3
    assert climb <= CLIMB_TOL_M
    assert "Mode STABILIZED" in run.gcs.statustexts and not any("Failsafe" in s for s in run.gcs.statustexts)
    assert collective < HOVER_FRAC
    assert all(on_ground(r) for r in after if not r.armed)
    assert not rows[-1].armed and on_ground(rows[-1])
    assert rows[-1].missed == 0


def test_rotorpy_without_a_height_source_refuses_what_needs_height_and_flies_stabilized(tmp_path: Path) -> None:
    """The plain bridge: no barometer, no GPS. Arming in AUTO.LOITER, a takeoff, LOITER and the flip are refused
    with the reason; STABILIZED arms (it flies the thrust it is given)."""
    with rotorpy_run(tmp_path, gps=False, duration_s=30.0) as run:
        g = run.gcs
        assert g.arm().result == DENIED
        run.wait_text("Arming denied: AUTO.LOITER needs a height source", 5.0, since=0)
        run.sticks = (0, 0, 0, 0)
        run.wait_sim(run.sim_time() + 0.2)
        assert g.set_mode(STABILIZED).result == ACCEPTED
        assert g.arm().result == ACCEPTED, g.statustexts[-4:]
        seen = len(g.statustexts)
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, TAKEOFF_M).result == DENIED
        assert g.set_mode(AUTO, LOITER).result == DENIED
        assert g.command(M.MAV_CMD_USER_1, 0, 1, FLIP_W_MAX, FLIP_RAMP_S).result == DENIED
        for text in ("Takeoff denied: no height source", "AUTO.LOITER denied: no height source",
                     "Flip denied: no height source"):
            run.wait_text(text, 5.0, since=seen)
        assert g.arm(False).result == ACCEPTED
        rows = run.truth()
    assert all(on_ground(r) for r in rows)
