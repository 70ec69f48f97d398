"""The onboard double flip over an impaired sim link (SITL --no-lockstep, real time), and a sweep for ``make fuzz``.

``flip(tmp, [--loss 0.1 ...])``: SITL free-running at --speed 1 with the given
impairments + daemon + a pymavlink GCS: arm, NAV_TAKEOFF to 3 m with the
flip queued (it starts after a settled hover), hover 3.5 s after it,
stop. The figures come from the SITL's truth log and --stats-json, and the
STATUSTEXTs the GCS heard. ``python -m benchmarks.lossy`` runs the sweep.

``lockstep_flight(tmp, [...])`` flies the same over the same impairments in
simulated time (lockstep, --speed 0, a fixed simulated length): the same
flight every run, whatever the machine's load (``--lockstep`` in the sweep).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink import mavutil

from sitl.stack import Stack

M = mavutil.mavlink
FLIP_CMD = 31010
T, QX, QY, WX, WY, WZ, Z, M1, ARMED = 0, 2, 3, 5, 6, 7, 10, 14, 18
SWEEP = (("10% loss", ["--loss", "0.1"]),
         ("10% loss, 1% dup, 1% reorder", ["--loss", "0.1", "--dup", "0.01", "--reorder", "0.01"]),
         ("10% loss + 2 ms jitter, 1% dup/reorder", ["--loss", "0.1", "--jitter-ms", "2", "--dup", "0.01",
                                                     "--reorder", "0.01"]),
         ("20% loss", ["--loss", "0.2"]), ("30% loss", ["--loss", "0.3"]))
# In simulated time (lockstep) there is no duplication or reordering; --delay-ms 0.4 each way stands in for the
# daemon's compute and loopback time on the wall clock (about 14 % of answers in time, 54 % a step late, 18 % two).
LOCKSTEP_SWEEP = (("10% loss", ["--loss", "0.1"]),
                  ("10% loss + 2 ms jitter", ["--loss", "0.1", "--jitter-ms", "2", "--delay-ms", "0.4"]),
                  ("20% loss + 2 ms jitter", ["--loss", "0.2", "--jitter-ms", "2", "--delay-ms", "0.4"]),
                  ("20% loss", ["--loss", "0.2"]), ("30% loss", ["--loss", "0.3"]))
FLIP_ENDS = ("FLIP: DONE", "FLIP: aborted", "Disarmed")  # the trajectory over, or the flip cut short
LOCKSTEP_AFTER_S = 3.5  # simulated seconds flown after FLIP: DONE (the tilt is judged 2-3 s after the rotation)


@dataclass
class LossyFlight:
    rotation_deg: float = math.nan
    tilt_after_deg: float = math.nan  # max tilt from 2 to 3 s after the rotation
    rate_after_rad_s: float = math.nan  # max |w| (any axis) over the same window
    min_altitude_m: float = math.nan
    armed_at_end: bool = False
    statustexts: list[str] = field(default_factory=list)
    sitl: dict[str, Any] = field(default_factory=dict)
    attempts: int = 1
    flip_window_s: tuple[float, float] = (math.nan, math.nan)
    armed_after: bool = False  # armed all through the window the tilt is judged on (truth log)

    @property
    def imu_warnings(self) -> int:
        return sum(t.startswith("IMU: ") for t in self.statustexts)

    @property
    def complete(self) -> bool:
        return any("FLIP: complete" in t for t in self.statustexts)

    @property
    def held_fraction(self) -> float:
        return self.sitl.get("held_commands", 0) / max(1, self.sitl.get("steps", 1))


def _tilt_deg(a: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(1.0 - 2.0 * (a[:, QX] ** 2 + a[:, QY] ** 2), -1.0, 1.0)))


def starved_during_flip(r: LossyFlight) -> bool:
    """Did a 20 ms-old command act from 0.5 s before the rotation to 3 s after it (the judged window)?"""
    return any(r.flip_window_s[0] - 0.5 <= t <= r.flip_window_s[1] + 3.0 for t in r.sitl.get("command_gaps", []))


def flip(tmp: Path, impair: list[str], daemon_extra: list[str] | None = None, attempts: int = 3) -> LossyFlight:
    """``flight`` again (up to ``attempts`` times) while the machine starved the controller of the CPU during the
    flip: real-time runs on a shared 2-core VM lose it for 30-100 ms now and then (a 20 ms-old command acting
    is the sign, 10 lost datagrams in a row the alternative at 10 % loss), and that is not what is measured."""
    for i in range(attempts):
        r = flight(tmp / f"try{i}", impair, daemon_extra)
        r.attempts = i + 1
        if not starved_during_flip(r):
            break
    return r


def flight(tmp: Path, impair: list[str], daemon_extra: list[str] | None = None, altitude_m: float = 3.0,
           hover_after_s: float = 3.5) -> LossyFlight:
    tmp.mkdir(parents=True, exist_ok=True)
    r = LossyFlight()
    s = Stack(tmp, speed=1.0, sitl_extra=["--no-lockstep", "--stats-json", str(tmp / "sitl.json"), *impair],
                      daemon_extra=daemon_extra)
    try:
        g = s.gcs
        g.wait_vehicle()
        assert g.arm().result == M.MAV_RESULT_ACCEPTED, g.statustexts
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, altitude_m).result == M.MAV_RESULT_ACCEPTED
        assert g.command(FLIP_CMD, 1, 2).result == M.MAV_RESULT_ACCEPTED, g.statustexts
        g.recv("STATUSTEXT", timeout_s=40, cond=lambda m: "FLIP: DONE" in m.text or "Disarmed" in m.text)
        deadline = time.monotonic() + hover_after_s
        while time.monotonic() < deadline:  # hover on, hearing what the vehicle says
            g.heartbeat()
            try:
                g.recv("STATUSTEXT", timeout_s=max(0.05, deadline - time.monotonic()))
            except AssertionError:
                pass
        hb = g.recv("HEARTBEAT", cond=lambda m: m.get_srcComponent() == 1)
        r.armed_at_end = bool(hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        r.statustexts = list(g.statustexts)
    finally:
        s.close()
    return judge(r, tmp / "sitl.json", s.truth_log)


def lockstep_flight(tmp: Path, impair: list[str], daemon_extra: list[str] | None = None, altitude_m: float = 3.0,
                    after_s: float = LOCKSTEP_AFTER_S, timeout_s: float = 120.0) -> LossyFlight:
    """The same flight in lockstep at --speed 0 over impairments in simulated time. Arm, takeoff and the queued
    flip go out in one go (within the rotors' 1 s spool-up, so the flight from arming on does not depend on when
    they arrive, and the link's fates start at arming); the GCS listens, in order, until the vehicle's clock
    (ATTITUDE.time_boot_ms, simulated time) is ``after_s`` past FLIP: DONE (or the flip's abort), then stops
    everything."""
    tmp.mkdir(parents=True, exist_ok=True)
    r = LossyFlight()
    s = Stack(tmp, speed=0.0, sitl_extra=["--stats-json", str(tmp / "sitl.json"), *impair],
                      daemon_extra=daemon_extra)
    try:
        g = s.gcs
        g.wait_vehicle()
        send = g.conn.mav.command_long_send
        send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        send(1, 1, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, altitude_m)
        send(1, 1, FLIP_CMD, 0, 1, 2, 0, 0, 0, 0, 0)
        acks: dict[int, int] = {}
        while len(acks) < 3:
            m = g.recv("COMMAND_ACK")
            acks[m.command] = m.result
        assert set(acks.values()) == {M.MAV_RESULT_ACCEPTED}, (acks, g.statustexts)
        deadline = time.monotonic() + timeout_s
        now_ms, stop_ms, beat = 0, None, 0.0
        while stop_ms is None or now_ms < stop_ms:
            assert time.monotonic() < deadline, f"no end of the flip within {timeout_s} s: {g.statustexts[-5:]}"
            if time.monotonic() > beat:
                g.heartbeat()
                beat = time.monotonic() + 1.0
            m = g.recv(["ATTITUDE", "STATUSTEXT"], timeout_s=deadline - time.monotonic())
            if m.get_type() == "ATTITUDE":
                now_ms = m.time_boot_ms
            elif stop_ms is None and any(end in m.text for end in FLIP_ENDS):
                stop_ms = now_ms + round(after_s * 1000)
        r.statustexts = list(g.statustexts)
    finally:
        s.close()
    r = judge(r, tmp / "sitl.json", s.truth_log)
    r.armed_at_end = r.armed_after  # the truth log's end races the shutdown (the daemon disarms on SIGTERM)
    return r


def judge(r: LossyFlight, stats_json: Path, truth_log: Path) -> LossyFlight:
    """The flight's figures from the SITL's counters and truth log."""
    r.sitl = json.loads(stats_json.read_text())
    a = np.loadtxt(truth_log, delimiter=",", skiprows=1)
    t = a[:, T]
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    r.rotation_deg = math.degrees(float(np.sum(a[:, WY] * dt)))
    turned = np.degrees(np.abs(np.cumsum(a[:, WY] * dt)))
    if turned[-1] > 90.0:
        t_start = t[np.argmax(turned >= 5.0)]
        t_end = t[np.argmax(turned >= turned[-1] - 5.0)]  # the rotation's end (post-flip wobble aside)
        r.flip_window_s = (float(t_start), float(t_end))
        w = (t >= t_end + 2.0) & (t <= t_end + 3.0)
        if w.any():
            r.tilt_after_deg = float(np.max(_tilt_deg(a[w])))
            r.rate_after_rad_s = float(np.max(np.abs(a[w, WX:WZ + 1])))
            r.armed_after = bool(np.all(a[w, ARMED] == 1.0))
        flying = (t >= t_start - 1.0) & (t <= t_end + 2.0)
        r.min_altitude_m = float(np.min(-a[flying, Z]))
    return r


def line(name: str, r: LossyFlight) -> str:
    st = r.sitl
    ok = abs(r.rotation_deg - 720.0) <= 20.0 and r.tilt_after_deg < 5.0 and r.armed_at_end
    head = (f"{name:<40} rotation {r.rotation_deg:6.1f} deg, tilt 2-3 s after {r.tilt_after_deg:5.2f} deg, "
            f"|w| {r.rate_after_rad_s:4.2f} rad/s, min alt {r.min_altitude_m:4.2f} m; ")
    tail = f"IMU warnings {r.imu_warnings}, {'complete' if r.complete else 'NOT complete'} -> " + (
        "survived" if ok else "FAILED")
    if "sim_link" in st:  # lockstep: the link in simulated time
        sl = st["sim_link"]
        return (head + f"lost {sl['samples_lost']}/{sl['samples']} samples, {sl['answers_lost']} answers, "
                f"commands late {100 * sl['late_fraction']:.0f} %, " + tail)
    lost = sum(st.get(d, {}).get("lost", 0) for d in ("tx", "rx"))
    sent = sum(st.get(d, {}).get("pushed", 0) for d in ("tx", "rx"))
    ages = st.get("command_ages", {})
    total = max(1, sum(ages.values()))
    late = "/".join(f"{100 * ages.get(str(k), 0) / total:.0f}" for k in range(3))
    return (head + f"lost {lost}/{sent} datagrams, commands held {100 * r.held_fraction:.0f} % "
            f"(acting 0/1/2 steps late: {late} %), "
            f"attempts {r.attempts} ({'starved' if starved_during_flip(r) else 'fed'}), " + tail)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.lossy", description=__doc__.split("\n")[0])
    p.add_argument("--pid", action="store_true", help="fly the PID baseline (ATT_CTRL 1) instead of ADRC")
    p.add_argument("--lockstep", action="store_true",
                   help="only the sweep in simulated time (lockstep), not the wall-clock one")
    args = p.parse_args(argv)
    runs = []
    if not args.lockstep:
        print("lossy sim link (500 Hz, --no-lockstep, real time), onboard double pitch flip from 3 m:")
        runs += [(name, impair, flip) for name, impair in SWEEP]
    runs += [(name, impair, lockstep_flight) for name, impair in LOCKSTEP_SWEEP]
    printed = False
    for name, impair, fly in runs:
        if fly is lockstep_flight and not printed:
            print("lossy sim link in simulated time (500 Hz, lockstep, seed 0), onboard double pitch flip from 3 m:")
            printed = True
        with tempfile.TemporaryDirectory(prefix="lossy_") as d:
            extra = None
            if args.pid:
                (Path(d) / "pid.yaml").write_text("ATT_CTRL: 1\n")
                extra = ["--params", str(Path(d) / "pid.yaml")]
            print(line(name, fly(Path(d), impair, extra)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
