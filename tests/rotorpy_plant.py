"""RotorPy 3.0.0's PX4 bridge as a plant for the daemon: a program the RotorPy tests start in a subprocess.

It runs ``rotorpy.vehicles.px4_multirotor.PX4Multirotor`` with ``px4_sihsim_quadx_params`` (PX4's SIH
quad-X), listening on TCP as PX4's simulators do (``tcpin:127.0.0.1:PORT``; the daemon connects with
``--sim tcp:127.0.0.1:PORT``), in lockstep: each step sends HIL_STATE_QUATERNION and HIL_SENSOR, waits up to
10 ms for HIL_ACTUATOR_CONTROLS (zero motors if none) and integrates; here it waits for the answer to
its own sample (``_fetch_latest_px4_control`` says why). Each step's truth, RotorPy's own state
(ENU/FLU, quaternion x y z w), is one JSON line in ``--truth``: the tests judge the flight by it.

The plain bridge flags only the accelerometer and gyro in HIL_SENSOR: no barometer, no GPS. ``--gps`` adds
the height source a real simulator has, HIL_GPS at 10 Hz (Gazebo's GPS plugin rate) from RotorPy's truth,
its altitude with noise (``GpsNoise``), so the daemon's HIL_GPS path is what holds the height.

Integrator: RotorPy's default is Radau (rtol 1e-3, max_step 0.01): 115 steps/s here, 2.2x slower than
real time at 250 Hz before the daemon's share. The rigid body with a 50 ms first-order rotor is not stiff,
so an explicit method does: RK23 (same max_step, scipy's default tolerances) ran 684 steps/s, and over 6 s
of roll doublets and a 6 rad/s flip-like torque pair it stayed within 3.5e-7 m and 3.2e-5 rad/s of
Radau's trajectory (RK45: 478 steps/s; LSODA: 556). Measured with a stand-alone loop over
``Multirotor.step``, 1500 steps of 4 ms.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time

import numpy as np

RATE_HZ = 250  # PX4Multirotor's lockstep rate here: the daemon's loop follows the IMU (dt from time_usec)
INTEGRATOR = {"method": "RK23", "max_step": 0.01}  # see the module docstring
GPS_PERIOD_S = 0.1  # 10 Hz
GPS_FIX_3D = 3
ANSWER_TIMEOUT_S = 2.0  # a step without an answer for this long flies zero motors (the daemon is gone)
ARMED_FLAG = 128  # MAV_MODE_FLAG_SAFETY_ARMED in HIL_ACTUATOR_CONTROLS.mode


class GpsNoise:
    """A GPS altitude error: white noise plus a slow first-order Gauss-Markov bias, seeded.

    sigma 0.1 m white, 0.1 m bias with a 60 s correlation time (the correlation time of Gazebo's GPS plugin).
    A good fix rather than a poor one: the test's 0.3 m hover band is judged by the truth, not by the fix."""

    def __init__(self, rng: np.random.Generator, white_m: float = 0.1, bias_m: float = 0.1,
                 tau_s: float = 60.0) -> None:
        self.rng, self.white_m, self.bias_m, self.tau_s = rng, white_m, bias_m, tau_s
        self.bias = float(rng.normal(0.0, bias_m))

    def sample(self, dt_s: float) -> float:
        a = np.exp(-dt_s / self.tau_s)
        self.bias = a * self.bias + float(self.rng.normal(0.0, self.bias_m * np.sqrt(1.0 - a * a)))
        return self.bias + float(self.rng.normal(0.0, self.white_m))


def make_vehicle(port: int, z0_m: float, gps: GpsNoise | None):
    from rotorpy.vehicles.px4_multirotor import PX4Multirotor
    from rotorpy.vehicles.px4_sihsim_quadx_params import quad_params

    class GpsBridge(PX4Multirotor):
        """The bridge plus HIL_GPS from the truth (``gps`` None: the plain bridge, no height source)."""

        gps_due = 0.0  # simulated time of the next HIL_GPS
        armed = False  # the last HIL_ACTUATOR_CONTROLS' armed flag, and its four motor commands
        controls = (0.0, 0.0, 0.0, 0.0)
        missed = 0  # steps flown on zero motors: no answer within ANSWER_TIMEOUT_S

        def _fetch_latest_px4_control(self, blocking=True):
            # RotorPy's own waits 10 ms for an answer and then flies zero motors; the next wait then takes
            # that late answer, so one slow step (a loaded machine) leaves every later step a step behind.
            # Lockstep here means this step's answer, matched by time_usec: deterministic whatever the
            # load. (The daemon's answer time against RotorPy's 10 ms is measured in `make bench`.)
            want = int(self.t * 1e6)
            deadline = time.monotonic() + ANSWER_TIMEOUT_S
            while (left := deadline - time.monotonic()) > 0.0:
                msg = self.conn.recv_match(type="HIL_ACTUATOR_CONTROLS", blocking=True, timeout=left)
                if msg is None or msg.time_usec != want:
                    continue
                self.armed = bool(msg.mode & ARMED_FLAG)
                self.controls = tuple(msg.controls[:4])
                return {"cmd_motor_speeds": [c * self.rotor_speed_max for c in msg.controls[:self.num_rotors]]}
            self.missed += 1
            return None

        def step(self, state, control, t_step):
            if gps is not None and self.gps_due <= self.t + 1e-9:
                self.gps_due += GPS_PERIOD_S
                lat, lon, alt = self.enu_to_geodetic(*state["x"])
                lat_e7, lon_e7, _ = self.geodetic_to_mavlink(lat, lon, alt)
                alt_mm = int(round((alt + gps.sample(GPS_PERIOD_S)) * 1000.0))
                vn, ve, vd = self._enu_to_ned_cmps(state["v"])
                speed = int(round(float(np.hypot(vn, ve))))
                self.conn.mav.hil_gps_send(int(self.t * 1e6), GPS_FIX_3D, lat_e7, lon_e7, alt_mm, 50, 80, speed,
                                           vn, ve, vd, 65535, 12)
            return super().step(state, control, t_step)

    state = {"x": np.array([0.0, 0.0, z0_m]), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
             "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.zeros(4)}
    vehicle = GpsBridge(quad_params, initial_state=state, mavlink_url=f"tcpin:127.0.0.1:{port}", lockstep=True,
                        integrator_kwargs=INTEGRATOR)
    return vehicle, state


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--truth", required=True,
                   help="JSON lines, one per step: t, x, v, q, w, rotor_speeds, and the daemon's armed flag and u")
    p.add_argument("--z0", type=float, default=0.0, help="initial height, m (ENU up)")
    p.add_argument("--gps", action="store_true", help="also send HIL_GPS at 10 Hz (a height source)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--duration", type=float, default=120.0, help="simulated seconds, then exit")
    a = p.parse_args()
    np.random.seed(a.seed)  # RotorPy's IMU noise draws from numpy's global generator
    gps = GpsNoise(np.random.default_rng(a.seed)) if a.gps else None
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    vehicle, state = make_vehicle(a.port, a.z0, gps)
    dt = 1.0 / RATE_HZ
    with open(a.truth, "w", buffering=1 << 16) as out:
        while not stop and vehicle.t < a.duration:
            state = vehicle.step(state, {"cmd_motor_speeds": np.zeros(4)}, dt)
            out.write(json.dumps({"t": round(vehicle.t, 6), "x": state["x"].tolist(), "v": state["v"].tolist(),
                                  "q": state["q"].tolist(), "w": state["w"].tolist(),
                                  "rotor_speeds": state["rotor_speeds"].tolist(), "armed": vehicle.armed,
                                  "u": list(vehicle.controls), "missed": vehicle.missed}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
