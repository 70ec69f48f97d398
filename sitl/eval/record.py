"""The offline loop's control-rate flight record: one row per control step, the truth beside the controller's.

Written as CSV (header row, SI units, names carry units and frames) or NPZ
(one array ``record`` plus ``columns``), chosen by the file suffix. The
offline loop (sitl/eval/offline.py) writes it; the metrics, figures and
reports read it.

A row holds two kinds of column, and each name says which it is:

- the truth, from the plant (sitl/plant/sim_plant.py), named as the served
  plant's truth log names it (sitl/server/truth_log.py): ``TRUTH_COLUMNS``;
- what the flight core computed, named as the daemon's flight record names
  it (autopilot/daemon/flight_log.py): ``CONTROLLER_COLUMNS``. The
  estimated attitude is ``qew..qez`` in both, ``qw..qz`` the true one in this
  record and the truth log. The ESO's rate estimate ``whx..whz`` has no
  column there (it logs the gyro, ``gx..gz``).

Columns:
    t_s                       simulated time of the IMU sample
    wx,wy,wz                  TRUE body rate (FRD, rad/s)
    wdx,wdy,wdz               desired body rate w_d (rad/s)
    qw,qx,qy,qz               TRUE attitude (body -> NED)
    qdw,qdx,qdy,qdz           desired attitude q_d
    qew,qex,qey,qez           ESTIMATED attitude (as in the daemon's flight record)
    zx,zy,zz                  TRUE total disturbance zeta (N m), rotor-acceleration reaction included
    zhx,zhy,zhz               ESO estimate zeta^ (N m)
    whx,why,whz               ESO rate estimate w^ (rad/s)
    tcx,tcy,tcz               torque commanded by the law (N m)
    tdx,tdy,tdz               torque delivered by the allocator (N m)
    m1..m4                    motor commands the core sent [0, 1], by output index (the truth
                              log's m1..m4 are those the plant applied, after link and delay)
    x,y,z                     TRUE position NED (m)
    vx,vy,vz                  TRUE velocity NED (m/s)
    ze,vze                    estimated z and vz (NED, m, m/s)
    thrust_n                  collective delivered (N)
    phase                     flip phase (autopilot.core.flip.FlipPhase), -1 outside a flip
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

COLUMNS: tuple[str, ...] = (
    "t_s", "wx", "wy", "wz", "wdx", "wdy", "wdz",
    "qw", "qx", "qy", "qz", "qdw", "qdx", "qdy", "qdz", "qew", "qex", "qey", "qez",
    "zx", "zy", "zz", "zhx", "zhy", "zhz", "whx", "why", "whz",
    "tcx", "tcy", "tcz", "tdx", "tdy", "tdz", "m1", "m2", "m3", "m4",
    "x", "y", "z", "vx", "vy", "vz", "ze", "vze", "thrust_n", "phase",
)
COL = {name: i for i, name in enumerate(COLUMNS)}
# The plant's truth, named as in the truth log (sitl/server/truth_log.py COLUMNS, same meaning).
TRUTH_COLUMNS: tuple[str, ...] = ("wx", "wy", "wz", "qw", "qx", "qy", "qz", "zx", "zy", "zz",
                                  "x", "y", "z", "vx", "vy", "vz")
# What the flight core computed (t_s, the sample's time, is both's).
CONTROLLER_COLUMNS: tuple[str, ...] = tuple(c for c in COLUMNS if c != "t_s" and c not in TRUTH_COLUMNS)


def write_record(path: str | Path, rows: np.ndarray) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if p.suffix == ".npz":
        np.savez_compressed(p, record=rows, columns=np.array(COLUMNS))
    else:
        np.savetxt(p, rows, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.9g")
    return p


def read_record(path: str | Path) -> np.ndarray:
    p = Path(path)
    if p.suffix == ".npz":
        with np.load(p) as data:
            cols = tuple(str(c) for c in data["columns"])
            if cols != COLUMNS:
                raise ValueError(f"{p}: unexpected columns")
            return np.asarray(data["record"])
    with p.open() as fh:
        header = fh.readline().strip().split(",")
    if tuple(header) != COLUMNS:
        raise ValueError(f"{p}: unexpected header")
    return np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
