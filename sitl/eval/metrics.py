"""Flight metrics from a flight record: tracking errors, attitude error vs q_d, altitude lost, ISE (eq 13).

Windows: rate errors over the maneuver (T1..T4 of the flip; the whole run
for hover scenarios); attitude error vs q_d at the end of the rotation (T4)
and ``settle_s`` later, and the largest tilt and body rate from then to the
end of the run (a vehicle still wobbling after the maneuver). ISE follows eq 13 on one axis; its disturbance term
is in the scenario's units reading: rad/s^2 (zeta / J) or N m.

Altitude lost is the height at the start of the rotation (the flip's INCREASE
phase, eq 14's T1) less the lowest height from then until
``ALTITUDE_AFTER_ROTATION_S`` after the rotation ends (T4 + 1 s, or the end
of the run if that comes first); the whole run for hover scenarios. Measured
from the start of the climb (T0), as it once was, it read 0 for almost every
flip: the climb buys the height the rotation then loses.

``compute_metrics`` reads a full record (sitl.eval.record.COLUMNS) or, given
``columns``, any table holding at least METRIC_COLUMNS (the offline loop's
lean path keeps only those): the same arithmetic either way. ``format_table``
is the text table the command lines print.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from sitl.eval.record import COL

# What compute_metrics reads; the lean offline path records these, in this order.
METRIC_COLUMNS: tuple[str, ...] = (
    "t_s", "wx", "wy", "wz", "wdx", "wdy", "wdz", "qw", "qx", "qy", "qz", "qdw", "qdx", "qdy", "qdz", "z",
    "tcx", "tcy", "tcz", "whx", "why", "whz", "zx", "zy", "zz", "zhx", "zhy", "zhz",
)


@dataclass(frozen=True)
class Metrics:
    peak_rate_error_rad_s: float
    rms_rate_error_rad_s: float
    attitude_error_deg_end: float
    attitude_error_deg_settled: float
    altitude_lost_m: float  # height at T1 less the lowest height until T4 + 1 s (hover: the whole run)
    rotation_deg: float  # about the maneuver axis, from the integrated true rate
    max_torque_nm: float
    torque_bound_nm: float
    saturation_time_s: float  # law output at its bound on any axis
    ise: float
    ise_units: str
    zeta_rms_error_ratio: float  # RMS(zeta - zeta^) / RMS(zeta) on the ISE axis
    # From settle_s after T4 to the end of the run (the last row if that is empty): is it still moving?
    tilt_after_settle_deg: float  # largest tilt from level (body z vs down)
    rate_after_settle_rad_s: float  # largest |w| on any axis

    def as_dict(self) -> dict[str, float | str]:
        return asdict(self)


def _cols(rec: np.ndarray, *names: str, col: Mapping[str, int] = COL) -> np.ndarray:
    return rec[:, [col[n] for n in names]]


def attitude_error_deg(rec: np.ndarray, columns: Mapping[str, int] | None = None) -> np.ndarray:
    """Angle of q_d^-1 (x) q per row, q and -q the same attitude."""
    col = COL if columns is None else columns
    q = _cols(rec, "qw", "qx", "qy", "qz", col=col)
    qd = _cols(rec, "qdw", "qdx", "qdy", "qdz", col=col)
    dot = np.abs(np.sum(q * qd, axis=1)).clip(0.0, 1.0)
    return np.degrees(2.0 * np.arccos(dot))


def _index_at(t: np.ndarray, t_s: float) -> int:
    return min(len(t) - 1, max(0, int(np.searchsorted(t, t_s - 1e-9))))


def altitude_lost_m(t: np.ndarray, z_ned_m: np.ndarray, window_s: tuple[float, float]) -> float:
    """Height at ``window_s[0]`` less the lowest height of the rows in ``window_s`` (ends included), >= 0."""
    i0 = _index_at(t, window_s[0])
    i1 = max(i0 + 1, int(np.searchsorted(t, window_s[1] + 1e-9, side="right")))
    return max(0.0, float(np.max(z_ned_m[i0:i1]) - z_ned_m[i0]))  # NED: larger z is lower


def compute_metrics(rec: np.ndarray, *, window_s: tuple[float, float], t_end_s: float, settle_s: float,
                    t_start_s: float, altitude_window_s: tuple[float, float], axis: int,
                    inertia_axis_kg_m2: float, units: str,
                    torque_bound_nm: tuple[float, float, float], dt_s: float,
                    columns: Mapping[str, int] | None = None) -> Metrics:
    col = COL if columns is None else columns
    t = rec[:, col["t_s"]]
    w = _cols(rec, "wx", "wy", "wz", col=col)
    wd = _cols(rec, "wdx", "wdy", "wdz", col=col)
    in_win = (t >= window_s[0] - 1e-9) & (t < window_s[1] - 1e-9)
    if not in_win.any():
        in_win = np.ones_like(t, dtype=bool)
    err = np.linalg.norm(w - wd, axis=1)[in_win]
    att = attitude_error_deg(rec, col)
    i_end = _index_at(t, t_end_s)
    i_set = _index_at(t, t_end_s + settle_s)
    z = rec[:, col["z"]]
    i0 = _index_at(t, t_start_s)
    altitude_lost = altitude_lost_m(t, z, altitude_window_s)
    rotation = float(np.sum(w[i0:, axis]) * dt_s)
    tc = _cols(rec, "tcx", "tcy", "tcz", col=col)
    bound = np.array(torque_bound_nm)
    at_bound = np.any(np.abs(tc) >= bound * (1.0 - 1e-6), axis=1)
    wh = _cols(rec, "whx", "why", "whz", col=col)[:, axis]
    zeta = rec[:, col[("zx", "zy", "zz")[axis]]]
    zhat = rec[:, col[("zhx", "zhy", "zhz")[axis]]]
    scale = 1.0 / inertia_axis_kg_m2 if units == "rad_s2" else 1.0
    ise = float(np.sum((w[:, axis] - wh) ** 2 + ((zeta - zhat) * scale) ** 2) * dt_s)
    rms_zeta = float(np.sqrt(np.mean(zeta ** 2)))
    rms_zerr = float(np.sqrt(np.mean((zeta - zhat) ** 2)))
    ise_units = "rad^2/s + (rad/s^2)^2 s" if units == "rad_s2" else "rad^2/s + (N m)^2 s"
    after = slice(min(i_set, len(t) - 1), None)
    qx, qy = rec[after, col["qx"]], rec[after, col["qy"]]
    tilt_after = np.degrees(np.arccos(np.clip(1.0 - 2.0 * (qx ** 2 + qy ** 2), -1.0, 1.0)))
    return Metrics(
        peak_rate_error_rad_s=float(np.max(err)),
        rms_rate_error_rad_s=float(np.sqrt(np.mean(err ** 2))),
        attitude_error_deg_end=float(att[i_end]),
        attitude_error_deg_settled=float(att[i_set]),
        altitude_lost_m=altitude_lost,
        rotation_deg=math.degrees(rotation),
        max_torque_nm=float(np.max(np.abs(tc))),
        torque_bound_nm=float(np.max(bound)),
        saturation_time_s=float(np.sum(at_bound) * dt_s),
        ise=ise,
        ise_units=ise_units,
        zeta_rms_error_ratio=rms_zerr / rms_zeta if rms_zeta > 1e-6 else 0.0,  # no disturbance: not judged
        tilt_after_settle_deg=float(np.max(tilt_after)),
        rate_after_settle_rad_s=float(np.max(np.abs(w[after]))),
    )


# How the command lines print metrics (python -m sitl offline, campaign --replay): key, label, unit.
METRIC_ROWS = (
    ("rotation_deg", "rotation achieved", "deg"),
    ("peak_rate_error_rad_s", "peak rate error", "rad/s"),
    ("rms_rate_error_rad_s", "RMS rate error", "rad/s"),
    ("attitude_error_deg_end", "attitude error vs q_d at T4", "deg"),
    ("attitude_error_deg_settled", "attitude error vs q_d, settled", "deg"),
    ("altitude_lost_m", "altitude lost", "m"),
    ("commands_late_fraction", "commands acting a step late or more", ""),
    ("samples_lost", "samples lost on the link", ""),
    ("answers_lost", "answers lost on the link", ""),
    ("tilt_after_settle_deg", "max tilt after settling", "deg"),
    ("rate_after_settle_rad_s", "max |w| after settling", "rad/s"),
    ("max_torque_nm", "max torque commanded", "N m"),
    ("torque_bound_nm", "torque bound", "N m"),
    ("saturation_time_s", "time at torque bound", "s"),
    ("ise", "ISE (eq 13)", ""),
    ("zeta_rms_error_ratio", "RMS zeta error / RMS zeta", ""),
)


def format_table(title: str, metrics: dict[str, float | str]) -> str:
    lines = [title, "-" * len(title)]
    for key, label, unit in METRIC_ROWS:
        if key in metrics:
            value = metrics[key]
            unit_s = metrics.get("ise_units", "") if key == "ise" else unit
            text = f"{value:.4g}" if isinstance(value, float) else str(value)
            lines.append(f"{label:<34} {text:>12} {unit_s}")
    return "\n".join(lines)
