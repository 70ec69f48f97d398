"""The vertical channel's height measurements: which source is fused, over what time, and their health check.

The barometer when a sample carries one, else GPS altitude (HIL_GPS, ~10 Hz: each fix corrects with the
time since the last one, so the complementary filter's bandwidth does not depend on the fix rate), as
PX4's EKF2 falls back from baro to GPS height (EKF2_HGT_REF). ``valid`` says a measurement arrived within
``HEIGHT_TIMEOUT_S``: without one the vertical channel is the accelerometer's double integral.

Health (PX4 EKF2's innovation checks): a measurement more than ``HEIGHT_GATE_M`` from the estimate is not
fused; when they have all been rejected for ``HEIGHT_REJECT_S`` the channel is reset to the measurement
and ``resets`` counts it. The estimator (autopilot/core/estimator.py) owns z and vz; this owns the rest.

The barometer arrives with every IMU sample; it is fused once in BARO_BLOCK samples, their mean over their
time, as EKF2 fuses at its 100 Hz filter rate what the sensors give faster. The filter's bandwidth (a few
rad/s) does not see the difference, the mean keeps the baro's noise as averaged as fusing each sample did,
and the fusion then costs a quarter of a control step's vertical channel.
"""

from __future__ import annotations

import math

HEIGHT_TIMEOUT_S = 1.0  # no height measurement for this long: not valid
HEIGHT_GATE_M = 2.0  # innovation gate (EKF2_GPS_P_GATE 5 sigma x EKF2_GPS_P_NOISE 0.5 m = 2.5 m; baro tighter)
HEIGHT_REJECT_S = 1.0  # measurements rejected this long: reset to the measurement
GPS_GAP_MAX_S = 0.5  # a GPS fix corrects with at most this much time since the last one
BARO_BLOCK = 4  # barometer samples per fusion (module docstring)


class HeightFusion:
    __slots__ = ("_t_s", "_height_t_s", "_baro_t_s", "_gps_t_s", "_rejected_s", "resets", "last_innovation_m",
                 "last_baro_m", "_n", "_sum_m", "_block_t_s")

    def __init__(self) -> None:
        # One clock, advanced by each sample's dt; the ages are read from it (one sum a sample, not three).
        self._t_s = 0.0
        self._height_t_s = -math.inf  # when the last height measurement (baro or GPS) was taken
        self._baro_t_s = -math.inf  # ... the last barometer sample: GPS height only without one
        self._gps_t_s = 0.0  # ... the last GPS fix (its correction's time step)
        self._rejected_s = 0.0  # measurements rejected by the innovation gate for this long
        self.resets = 0  # the channel reset to a measurement after persistent rejection
        self.last_innovation_m = 0.0  # measured minus estimated height of the last measurement
        self.last_baro_m: float | None = None
        self._n = 0  # barometer samples in the block so far, their sum, and when the block began
        self._sum_m = 0.0
        self._block_t_s = 0.0

    def restart_block(self) -> None:
        """The next barometer sample starts a block (arming: the blocks' phase does not depend on the samples
        before it), the one in progress dropped."""
        self._n, self._sum_m, self._block_t_s = 0, 0.0, self._t_s

    @property
    def valid(self) -> bool:
        return self._t_s - self._height_t_s < HEIGHT_TIMEOUT_S

    @property
    def baro_fresh(self) -> bool:
        return self.last_baro_m is not None and self._t_s - self._baro_t_s < HEIGHT_TIMEOUT_S

    def correct(self, z_m: float, vz_m_s: float, initialised: bool, baro_alt_m: float | None,
                gps_alt_m: float | None, pos_gain_1_s: float, vel_gain_1_s2: float,
                dt_s: float) -> tuple[float, float, bool]:
        """This sample's measurement (if any) applied to the predicted (NED) z and vz: (z, vz, initialised)."""
        t = self._t_s = self._t_s + dt_s
        if baro_alt_m is not None and math.isfinite(baro_alt_m):
            self.last_baro_m = baro_alt_m
            self._baro_t_s = self._height_t_s = t
            n = self._n + 1
            total = self._sum_m + baro_alt_m
            if n < BARO_BLOCK and initialised:  # (the first sample starts the channel at once)
                self._n, self._sum_m = n, total
                return z_m, vz_m_s, initialised
            self._n, self._sum_m = 0, 0.0
            height, span = total / n, t - self._block_t_s
            self._block_t_s = t
            cap = 2.0 * BARO_BLOCK * dt_s  # the baro back after a gap corrects as a block, not as the gap
            span = span if span < cap else cap
        elif gps_alt_m is not None and math.isfinite(gps_alt_m):
            gap, self._gps_t_s = t - self._gps_t_s, t
            if t - self._baro_t_s < HEIGHT_TIMEOUT_S:  # the barometer first
                return z_m, vz_m_s, initialised
            self._height_t_s = t
            height, span = gps_alt_m, (gap if gap < GPS_GAP_MAX_S else GPS_GAP_MAX_S)
        else:
            return z_m, vz_m_s, initialised
        if not initialised:
            return -height, 0.0, True
        err = -height - z_m
        self.last_innovation_m = -err
        if abs(err) > HEIGHT_GATE_M:
            self._rejected_s += span
            if self._rejected_s < HEIGHT_REJECT_S:
                return z_m, vz_m_s, True
            # vz too: what takes the estimate this far from the measurement is a vertical speed gone wrong.
            self.resets += 1
            self._rejected_s = 0.0
            return -height, 0.0, True
        self._rejected_s = 0.0
        return z_m + pos_gain_1_s * err * span, vz_m_s + vel_gain_1_s2 * err * span, True
