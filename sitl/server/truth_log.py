"""The served plant's ground-truth log: one CSV row per physics step.

Columns (SI units, frames as autopilot/core/frames.py):

    t                 simulation time of the state, s
    qw qx qy qz       attitude, Hamilton scalar first, body FRD -> NED
    wx wy wz          body rate, FRD, rad/s
    x y z             position, NED, m (z = 0 on the ground, negative above it)
    vx vy vz          velocity, NED, m/s
    m1 m2 m3 m4       motor commands applied over [t, t + dt), [0, 1], by output index
    armed             1 if the controller's last command was armed, else 0
    on_ground         1 while resting on the ground plane
    zx zy zz          total disturbance zeta = -w x Jw + G_a + xi over the step (paper eq 6), N m

and, when the plant sends ESC telemetry (``rotor_speeds``; the columns the
ESC_STATUS reports are checked against), four more:

    o1 o2 o3 o4       true rotor speeds Omega at t, rad/s, by output index

Numbers are written with ``repr`` (shortest round-trip form), so a run is
byte-identical for a seed. Rows are buffered in memory and written whole:
at least once a second of wall time (checked per row, on a monotonic clock)
and on ``close``, so the file on disk always ends with a complete row and
nothing written before a flush is lost if the process dies later.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType

from sitl.plant.state import PlantState

COLUMNS = ("t", "qw", "qx", "qy", "qz", "wx", "wy", "wz", "x", "y", "z", "vx", "vy", "vz",
           "m1", "m2", "m3", "m4", "armed", "on_ground", "zx", "zy", "zz")
ROTOR_COLUMNS = ("o1", "o2", "o3", "o4")
FLUSH_INTERVAL_S = 1.0
_ROW = ",".join(["%r"] * 18 + ["%d", "%d"] + ["%r"] * 3) + "\n"
_ROTORS = ",%r,%r,%r,%r\n"


class TruthLog:
    """Append-only CSV writer; ``path=None`` gives a no-op log with the same interface."""

    def __init__(self, path: str | Path | None, flush_interval_s: float = FLUSH_INTERVAL_S,
                 clock: Callable[[], float] = time.monotonic, rotor_speeds: bool = False) -> None:
        self.path = Path(path) if path is not None else None
        self.columns = COLUMNS + ROTOR_COLUMNS if rotor_speeds else COLUMNS
        self._rotors = rotor_speeds
        self.rows_written = 0
        self._pending: list[str] = []
        self._interval = flush_interval_s
        self._clock = clock
        self._file = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "w", encoding="ascii", newline="")  # noqa: SIM115 - closed in close()
            self._file.write(",".join(self.columns) + "\n")
            self._file.flush()
        self._next_flush = clock() + flush_interval_s

    def row(self, t_s: float, state: PlantState, motors: tuple[float, float, float, float], armed: bool,
            zeta_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Log ``state`` at ``t_s`` and the command applied from it."""
        if self._file is None:
            return
        q, w, p, v = state.q, state.rate_rad_s, state.pos_ned_m, state.vel_ned_m_s
        row = _ROW % (t_s, q[0], q[1], q[2], q[3], w[0], w[1], w[2], p[0], p[1], p[2], v[0], v[1], v[2],
                      motors[0], motors[1], motors[2], motors[3], armed, state.on_ground,
                      zeta_nm[0], zeta_nm[1], zeta_nm[2])
        if self._rotors:
            o = state.rotor_speed_rad_s
            row = row[:-1] + _ROTORS % (o[0], o[1], o[2], o[3])
        self._pending.append(row)
        if self._clock() >= self._next_flush:
            self.flush()

    def flush(self) -> None:
        if self._file is None:
            return
        if self._pending:
            self._file.write("".join(self._pending))
            self.rows_written += len(self._pending)
            self._pending.clear()
        self._file.flush()
        self._next_flush = self._clock() + self._interval

    def close(self) -> None:
        if self._file is None:
            return
        try:
            self.flush()
        finally:
            self._file.close()
            self._file = None

    def __enter__(self) -> TruthLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
