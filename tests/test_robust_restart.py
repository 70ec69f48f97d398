"""Processes that die mid-flight: the SITL, the daemon, a ground station; the survivors carry on safely.

* SITL killed in flight: the daemon disarms (IMU lost after COM_SIM_LOSS_T (2.5 s) of
  wall time), and a SITL restarted on the same port is taken as a new time
  base without restarting the daemon: it arms and flies again.
* Daemon killed in flight: the lockstep SITL keeps resending its sample and
  does not crash; a new daemon picks it up, and the vehicle can fly again.
  Both over UDP and over TCP (the daemon reconnects to a restarted SITL, a
  restarted daemon's connection is taken once the old one is gone).
* A ground station streaming OFFBOARD setpoints killed: the offboard-loss
  failsafe (COM_OF_LOSS_T) levels the vehicle in AUTO.LOITER.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from autopilot.daemon.flight_log import FlightLog
from autopilot.daemon.sim_link import SimStepper
from autopilot.mavlink.link import MavLink
from sitl.server.hil_messages import HilCodec

import harness
import robust_helpers

M = harness.mavutil.mavlink
AUTO, LOITER = 4, 3
OFFBOARD = 6
PLANT = ("127.0.0.1", 4560)


def is_vehicle(m: object) -> bool:
    return m.get_srcComponent() == 1  # type: ignore[attr-defined]


def in_loiter(m: object) -> bool:
    return is_vehicle(m) and (m.custom_mode >> 16) & 0xFF == AUTO and m.custom_mode >> 24 == LOITER  # type: ignore


def take_off(g: harness.Gcs, alt_m: float = 3.0) -> None:
    assert g.arm().result == M.MAV_RESULT_ACCEPTED, g.statustexts
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m).result == M.MAV_RESULT_ACCEPTED
    g.recv("HEARTBEAT", timeout_s=60, cond=in_loiter)


def kill(p: harness.Proc) -> None:
    p.p.send_signal(signal.SIGKILL)
    p.p.wait(10)


def truth(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.mark.parametrize("transport", ["udp", "tcp"])
def test_a_sitl_killed_in_flight_disarms_the_daemon_and_a_restarted_one_flies_again(tmp_path: Path,
                                                                                    transport: str) -> None:
    with harness.stack(tmp_path, transport=transport) as s:
        g = s.gcs
        g.wait_vehicle()
        take_off(g)
        kill(s.sitl)
        text = g.recv("STATUSTEXT", timeout_s=10, cond=lambda m: "IMU lost" in m.text)
        assert text.severity == M.MAV_SEVERITY_CRITICAL
        g.recv("HEARTBEAT", cond=lambda m: is_vehicle(m) and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        (tmp_path / "second").mkdir()
        s.sitl, _ = harness.start_sitl(tmp_path / "second", extra=["--port", str(s.sim_port)], transport=transport)
        s.procs.append(s.sitl)
        g.recv("STATUSTEXT", timeout_s=20, cond=lambda m: "new time base" in m.text)
        g.wait_vehicle()  # STANDBY again: samples flow on the new time base
        deadline = time.monotonic() + 20
        while g.arm().result != M.MAV_RESULT_ACCEPTED:  # the estimate settles on the new plant first
            assert time.monotonic() < deadline, g.statustexts[-5:]
            time.sleep(0.2)
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0).result == M.MAV_RESULT_ACCEPTED
        g.recv("HEARTBEAT", timeout_s=60, cond=in_loiter)
    assert s.daemon.p.returncode == 0, s.daemon.stderr()
    second = truth(tmp_path / "second" / "sitl_truth.csv")
    assert -second[-1, 10] > 2.5, "the restarted plant's vehicle did not climb"
    assert "Traceback" not in s.daemon.stderr()


@pytest.mark.parametrize("transport", ["udp", "tcp"])
def test_a_daemon_killed_in_flight_leaves_the_sitl_resending_and_a_new_daemon_flies_it(tmp_path: Path,
                                                                                       transport: str) -> None:
    with harness.stack(tmp_path, transport=transport) as s:
        g = s.gcs
        g.wait_vehicle()
        take_off(g)
        kill(s.daemon)
        time.sleep(0.5)  # the lockstep SITL waits, resending its sample every 100 ms
        assert s.sitl.p.poll() is None, s.sitl.stderr()
        s.daemon = harness.start_daemon(tmp_path, s.sim_port, s.gcs_port, s.api_port, name="daemon2",
                                        transport=transport)
        s.procs.append(s.daemon)
        g.wait_vehicle()
        s.sitl.wait_log(r"peer 127\.0\.0\.1:\d+ \(was ")  # the plant took the new daemon as its peer
        # The new daemon starts disarmed: the vehicle falls and lands; then it flies again.
        g.recv("EXTENDED_SYS_STATE", timeout_s=60, cond=lambda m: m.landed_state == M.MAV_LANDED_STATE_ON_GROUND)
        deadline = time.monotonic() + 20
        while g.arm().result != M.MAV_RESULT_ACCEPTED:
            assert time.monotonic() < deadline, g.statustexts[-5:]
            time.sleep(0.2)
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0).result == M.MAV_RESULT_ACCEPTED
        g.recv("HEARTBEAT", timeout_s=60, cond=in_loiter)
    assert s.sitl.p.returncode == 0
    resends = int(re.search(r"resends (\d+)", s.sitl.stderr())[1])  # type: ignore[index]
    assert resends >= 3, s.sitl.stderr()
    assert -truth(s.truth_log)[-1, 10] > 2.5


def test_a_ground_station_killed_mid_offboard_triggers_the_offboard_loss_failsafe(tmp_path: Path) -> None:
    with harness.stack(tmp_path, speed=1.0) as s:
        g = s.gcs
        g.wait_vehicle()
        take_off(g)
        gcs = subprocess.Popen([sys.executable, "-m", "autopilot.gcs", "--port", str(s.api_port), "rates", "0", "0",
                                "0", "0.33", "--duration", "60"], cwd=harness.REPO, env=harness.env(),
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            g.recv("HEARTBEAT", timeout_s=30, cond=lambda m: is_vehicle(m) and (m.custom_mode >> 16) & 0xFF
                   == OFFBOARD)
            time.sleep(1.0)
            gcs.send_signal(signal.SIGKILL)
            gcs.wait(10)
            t_kill = time.monotonic()
            g.heartbeat()
            text = g.recv("STATUSTEXT", timeout_s=10, cond=lambda m: "offboard setpoints lost" in m.text)
            assert text.severity == M.MAV_SEVERITY_CRITICAL
            assert time.monotonic() - t_kill < 3.0
            hb = g.recv("HEARTBEAT", cond=in_loiter)
            assert hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED  # level and holding, not dropped
        finally:
            if gcs.poll() is None:
                gcs.kill()
                gcs.wait()


def test_a_daemon_paused_longer_than_com_sim_loss_t_in_lockstep_resumes_armed_not_failsafed(tmp_path: Path) -> None:
    """Its own stall (SIGSTOP, or a VM losing the CPU) is not the plant's silence: no IMU-lost failsafe."""
    with harness.stack(tmp_path) as s:
        g = s.gcs
        g.wait_vehicle()
        take_off(g)
        s.daemon.p.send_signal(signal.SIGSTOP)
        time.sleep(3.0)  # > COM_SIM_LOSS_T (2.5 s) of wall time
        s.daemon.p.send_signal(signal.SIGCONT)
        g.heartbeat()
        for _ in range(3):
            hb = g.recv("HEARTBEAT", cond=is_vehicle)
            assert hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, g.statustexts[-5:]
        assert not any("IMU lost" in t for t in g.statustexts), g.statustexts
    assert "daemon loop stalled" in s.daemon.stderr()


def sim_link_of(v: robust_helpers.Flying, tmp_path: Path, wall: list[float]) -> SimStepper:
    """The daemon's sim-link stepper on ``v``'s commander, without sockets, on the clock ``wall[0]``."""
    return SimStepper(v.cmd, MavLink("sim", 1, 1, None), FlightLog(tmp_path / "flight_record.csv"),
                      lambda: None, lambda: None, lambda: False, clock=lambda: wall[0])


@pytest.mark.parametrize("resent", [True, False])
def test_after_its_own_stall_the_daemon_takes_the_plants_resends_as_a_live_imu_link(tmp_path: Path,
                                                                                   resent: bool) -> None:
    """The lockstep plant resends its sample while the daemon is stopped; a resend is not stepped, but it shows
    the plant is there. Without one, the same 3 s of silence is the IMU-lost failsafe."""
    v = robust_helpers.snapshot("loiter").copy()
    wall = [100.0]
    st = sim_link_of(v, tmp_path, wall)
    try:
        frame = HilCodec().sensor(round(v.plant.t_s * 1e6), v.plant.sample())  # the next sample in sensor time
        st.on_datagram(frame, PLANT)  # stepped
        assert st.steps == 1 and v.cmd.armed
        wall[0] += 3.0  # the daemon was not scheduled for 3 s > COM_SIM_LOSS_T 2.5 s
        if resent:
            st.on_datagram(frame, PLANT)  # the plant's resend, read first when the daemon runs again
        v.cmd.check_links(wall[0] + 0.005)  # the next tick's watchdogs
        assert v.cmd.armed is resent and st.duplicates == int(resent) and st.steps == 1
    finally:
        st.flight_log.close()
