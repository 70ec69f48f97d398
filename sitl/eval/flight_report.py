"""Reading a flight over MAVLink back: the SITL truth log joined with the daemon's flight record.

The record is the daemon's ULog (``load_ulog_record``: w_d from vehicle_rates_setpoint, zeta^ from
adrc_status, the flip phase from flip_status, read with pyulog, the reader PX4 users run) or its CSV flight
record (``load_csv``), in the same columns. Both are stamped with simulation time (the truth row at t is the
state the HIL_SENSOR with time_usec = t was made from), so they join exactly on t. From them: the demo's
result table (rotation achieved, final attitude error, peak and RMS rate error, altitude lost) and the
paper's figures (w vs w_d, attitude, altitude and vertical speed, zeta^ vs zeta).

Altitude lost is measured as the offline metrics measure it
(sitl/eval/metrics.py): from the height at the start of the rotation (the
first INCREASE row) to the lowest height until 1 s after the rotation ends.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from autopilot.core.flip import ALTITUDE_AFTER_ROTATION_S

FLIP_PHASES = (1.0, 2.0, 3.0)  # INCREASE, TOP, DECREASE (autopilot.core.flip.FlipPhase)


def load_csv(path: str | Path) -> dict[str, np.ndarray]:
    """A CSV with a header row as columns of floats (truth log, flight record)."""
    p = Path(path)
    with p.open() as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        data = np.zeros((0, len(header)))
    return {name: data[:, i] for i, name in enumerate(header)}


def load_ulog_record(path: str | Path) -> dict[str, np.ndarray]:
    """A daemon ULog as the flight record's columns the report reads: t_s, phase (-1 outside a flip),
    wdx..wdz, zhx..zhz. pyulog is imported here: the plot and test extras install it (the demo's)."""
    from pyulog import ULog

    u = ULog(str(path), ["vehicle_rates_setpoint", "adrc_status", "flip_status"])
    sp = u.get_dataset("vehicle_rates_setpoint").data
    adrc = u.get_dataset("adrc_status").data
    t_us = sp["timestamp"].astype(np.int64)
    if not np.array_equal(t_us, adrc["timestamp"].astype(np.int64)):
        raise ValueError(f"{path}: vehicle_rates_setpoint and adrc_status are not logged at the same steps")
    phase = np.full(len(t_us), -1.0)
    try:
        flip = u.get_dataset("flip_status").data
    except (KeyError, IndexError, ValueError):  # pyulog: no such topic logged (a flight without a flip)
        flip = None
    if flip is not None:
        at = np.searchsorted(t_us, flip["timestamp"].astype(np.int64))
        ok = (at < len(t_us)) & (t_us[np.minimum(at, len(t_us) - 1)] == flip["timestamp"])
        phase[at[ok]] = flip["phase"][ok].astype(float)
    out = {"t_s": t_us * 1e-6, "phase": phase}
    for c, name in zip("xyz", ("roll", "pitch", "yaw")):
        out[f"wd{c}"] = sp[name].astype(float)
    for i, c in enumerate("xyz"):
        out[f"zh{c}"] = adrc[f"zeta_hat[{i}]"].astype(float)
    return out


@dataclass(frozen=True)
class FlightSummary:
    rotation_deg: float  # about the flip axis, integrated true rate over the whole maneuver
    final_attitude_error_deg: float  # tilt from level 1 s after the rotation ends (level recovery)
    peak_rate_error_rad_s: float  # |w_true - w_d| over the rotation phases
    rms_rate_error_rad_s: float
    altitude_lost_m: float  # rotation start altitude less the lowest altitude until 1 s after the rotation
    min_altitude_in_flip_m: float  # lowest altitude from flip start to 2 s after the rotation
    flip_duration_s: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def join(truth: dict[str, np.ndarray], record: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Indices (truth_idx, record_idx) of rows at the same simulation time (us)."""
    tt = np.round(truth["t"] * 1e6).astype(np.int64)
    tr = np.round(record["t_s"] * 1e6).astype(np.int64)
    common, it, ir = np.intersect1d(tt, tr, return_indices=True)
    return it, ir


def tilt_deg(qw: np.ndarray, qx: np.ndarray, qy: np.ndarray, qz: np.ndarray) -> np.ndarray:
    c = 1.0 - 2.0 * (qx * qx + qy * qy)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def summarize(truth: dict[str, np.ndarray], record: dict[str, np.ndarray], axis: int = 1) -> FlightSummary:
    it, ir = join(truth, record)
    if len(it) < 2:
        raise ValueError("truth log and flight record share no time stamps")
    t = truth["t"][it]
    dt = float(np.median(np.diff(t)))
    phase = record["phase"][ir]
    in_flip = np.isin(phase, FLIP_PHASES)
    w_name = ("wx", "wy", "wz")[axis]
    w = np.stack([truth[c][it] for c in ("wx", "wy", "wz")], axis=1)
    wd = np.stack([record[c][ir] for c in ("wdx", "wdy", "wdz")], axis=1)
    alt = -truth["z"][it]
    if in_flip.any():
        err = np.linalg.norm(w - wd, axis=1)[in_flip]
        in_maneuver = phase >= 0.0  # the whole maneuver, recovery included: where the vehicle ends up
        rotation = float(np.degrees(np.sum(truth[w_name][it][in_maneuver]) * dt))
        first = int(np.argmax(phase >= 0.0))
        rotation_start = int(np.argmax(in_flip))  # the first INCREASE row: eq 14's T1
        last_flip = int(np.nonzero(in_flip)[0][-1])
        after = alt[rotation_start:last_flip + round(ALTITUDE_AFTER_ROTATION_S / dt) + 1]
        lost = max(0.0, float(alt[rotation_start]) - float(np.min(after)))
        min_alt = float(np.min(alt[first:last_flip + round(2.0 / dt)]))
        duration = float(np.sum(in_flip) * dt)
        k = min(len(it) - 1, last_flip + round(1.0 / dt))  # round: int(1 / 0.00199999...) is 499 steps
        final_err = float(tilt_deg(*(np.array([truth[c][it][k]]) for c in ("qw", "qx", "qy", "qz")))[0])
    else:
        err = np.zeros(1)
        rotation, lost, duration, min_alt, final_err = 0.0, 0.0, 0.0, math.nan, math.nan
    return FlightSummary(rotation, final_err, float(np.max(err)), float(np.sqrt(np.mean(err ** 2))), lost,
                         min_alt, duration)


def plot_flight(truth: dict[str, np.ndarray], record: dict[str, np.ndarray], path: Path,
                title: str = "") -> Path:
    """The paper's figures for one flight: Fig 3 (w vs w_d), Fig 4 (attitude, altitude, vz), zeta^ vs zeta."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    it, ir = join(truth, record)
    t = truth["t"][it]
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    for c, lab in (("x", "roll"), ("y", "pitch"), ("z", "yaw")):
        ax[0].plot(t, truth[f"w{c}"][it], label=f"w {lab}")
        ax[0].plot(t, record[f"wd{c}"][ir], "--", label=f"w_d {lab}")
    ax[0].set_ylabel("body rate (rad/s)")
    ax[0].legend(ncol=3, fontsize=8)
    qw, qx, qy, qz = (truth[c][it] for c in ("qw", "qx", "qy", "qz"))
    roll = np.degrees(np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy)))
    pitch = np.degrees(np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1, 1)))
    yaw = np.degrees(np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)))
    for v, lab in ((roll, "roll"), (pitch, "pitch"), (yaw, "yaw")):
        ax[1].plot(t, v, label=lab)
    ax[1].set_ylabel("attitude, Euler (deg)\n(display only)")
    ax[1].legend(ncol=3, fontsize=8)
    ax[2].plot(t, -truth["z"][it], label="altitude (m)")
    ax[2].plot(t, -truth["vz"][it], label="vertical speed up (m/s)")
    ax[2].legend(fontsize=8)
    ax[2].set_ylabel("altitude / climb")
    if "zy" in truth:
        for c in ("x", "y", "z"):
            ax[3].plot(t, truth[f"z{c}"][it], label=f"zeta {c}")
            ax[3].plot(t, record[f"zh{c}"][ir], "--", label=f"zeta^ {c}")
    ax[3].set_ylabel("disturbance (N m)")
    ax[3].set_xlabel("simulation time (s)")
    ax[3].legend(ncol=3, fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
