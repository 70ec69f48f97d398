"""The onboard double flip over an impaired sim link (SITL --no-lockstep, real time), and a sweep for ``make fuzz``.

``flip(tmp, [--loss 0.1 ...])``: SITL free-running at --speed 1 with the given
impairments + daemon + a pymavlink GCS: arm, NAV_TAKEOFF to 3 m with the
flip queued (it starts after a settled hover), hover 3.5 s after it,
stop. The figures come from the SITL's truth log and --stats-json, and the
STATUSTEXTs the GCS heard. ``python -m benchmarks.lossy`` runs the sweep.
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

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))
import harness  # noqa: E402

M = mavutil.mavlink
FLIP_CMD = 31010
T, QX, QY, WX, WY, WZ, Z, M1, ARMED = 0, 2, 3, 5, 6, 7, 10, 14, 18
SWEEP = (("10% loss", ["--loss", "0.1"]),
         ("10% loss, 1% dup, 1% reorder", ["--loss", "0.1", "--dup", "0.01", "--reorder", "0.01"]),
         ("10% loss + 2 ms jitter, 1% dup/reorder", ["--loss", "0.1", "--jitter-ms", "2", "--dup", "0.01",
                                                     "--reorder", "0.01"]),
         ("20% loss", ["--loss", "0.2"]), ("30% loss", ["--loss", "0.3"]))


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
    s = harness.Stack(tmp, speed=1.0, sitl_extra=["--no-lockstep", "--stats-json", str(tmp / "sitl.json"), *impair],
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
    r.sitl = json.loads((tmp / "sitl.json").read_text())
    a = np.loadtxt(s.truth_log, delimiter=",", skiprows=1)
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
        flying = (t >= t_start - 1.0) & (t <= t_end + 2.0)
        r.min_altitude_m = float(np.min(-a[flying, Z]))
    return r


def line(name: str, r: LossyFlight) -> str:
    st = r.sitl
    lost = sum(st.get(d, {}).get("lost", 0) for d in ("tx", "rx"))
    sent = sum(st.get(d, {}).get("pushed", 0) for d in ("tx", "rx"))
    ok = abs(r.rotation_deg - 720.0) <= 20.0 and r.tilt_after_deg < 5.0 and r.armed_at_end
    return (f"{name:<40} rotation {r.rotation_deg:6.1f} deg, tilt 2-3 s after {r.tilt_after_deg:5.2f} deg, "
            f"|w| {r.rate_after_rad_s:4.2f} rad/s, min alt {r.min_altitude_m:4.2f} m; lost {lost}/{sent} datagrams, "
            f"commands held {100 * r.held_fraction:.0f} %, IMU warnings {r.imu_warnings}, "
            f"attempts {r.attempts} ({'starved' if starved_during_flip(r) else 'fed'}), "
            f"{'complete' if r.complete else 'NOT complete'} -> {'survived' if ok else 'FAILED'}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.lossy", description=__doc__.split("\n")[0])
    p.add_argument("--pid", action="store_true", help="fly the PID baseline (ATT_CTRL 1) instead of ADRC")
    args = p.parse_args(argv)
    print("lossy sim link (500 Hz, --no-lockstep, real time), onboard double pitch flip from 3 m:")
    for name, impair in SWEEP:
        with tempfile.TemporaryDirectory(prefix="lossy_") as d:
            extra = None
            if args.pid:
                (Path(d) / "pid.yaml").write_text("ATT_CTRL: 1\n")
                extra = ["--params", str(Path(d) / "pid.yaml")]
            print(line(name, flip(Path(d), impair, extra)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
