"""The vertical channel's height measurements: which source is fused, over what time, and their health check.

The barometer when a sample carries one, else GPS altitude (HIL_GPS, ~10 Hz: each fix corrects with the
time since the last one, so the complementary filter's bandwidth does not depend on the fix rate), as
PX4's EKF2 falls back from baro to GPS height (EKF2_HGT_REF). ``valid`` says a measurement arrived within
``HEIGHT_TIMEOUT_S``: without one the vertical channel is the accelerometer's double integral.

Health (PX4 EKF2's innovation checks): a measurement more than ``HEIGHT_GATE_M`` from the estimate is not
fused; when they have all been rejected for ``HEIGHT_REJECT_S`` the channel is reset to the measurement
and ``resets`` counts it. The estimator (autopilot/core/estimator.py) owns z and vz; this owns the rest.
"""

from __future__ import annotations

import math

HEIGHT_TIMEOUT_S = 1.0  # no height measurement for this long: not valid
HEIGHT_GATE_M = 2.0  # innovation gate (EKF2_GPS_P_GATE 5 sigma x EKF2_GPS_P_NOISE 0.5 m = 2.5 m; baro tighter)
HEIGHT_REJECT_S = 1.0  # measurements rejected this long: reset to the measurement
GPS_GAP_MAX_S = 0.5  # a GPS fix corrects with at most this much time since the last one


class HeightFusion:
    __slots__ = ("age_s", "baro_age_s", "_gps_gap_s", "_rejected_s", "resets", "last_innovation_m", "last_baro_m")

    def __init__(self) -> None:
        self.age_s = math.inf  # since the last height measurement (baro or GPS)
        self.baro_age_s = math.inf  # since the last barometer sample: GPS height only without one
        self._gps_gap_s = 0.0  # since the last GPS fix (its correction's time step)
        self._rejected_s = 0.0  # measurements rejected by the innovation gate for this long
        self.resets = 0  # the channel reset to a measurement after persistent rejection
        self.last_innovation_m = 0.0  # measured minus estimated height of the last measurement
        self.last_baro_m: float | None = None

    @property
    def valid(self) -> bool:
        return self.age_s < HEIGHT_TIMEOUT_S

    @property
    def baro_fresh(self) -> bool:
        return self.last_baro_m is not None and self.baro_age_s < HEIGHT_TIMEOUT_S

    def correct(self, z_m: float, vz_m_s: float, initialised: bool, baro_alt_m: float | None,
                gps_alt_m: float | None, pos_gain_1_s: float, vel_gain_1_s2: float,
                dt_s: float) -> tuple[float, float, bool]:
        """This sample's measurement (if any) applied to the predicted (NED) z and vz: (z, vz, initialised)."""
        self.age_s += dt_s
        self.baro_age_s += dt_s
        self._gps_gap_s += dt_s
        if baro_alt_m is not None and math.isfinite(baro_alt_m):
            self.last_baro_m = baro_alt_m
            self.baro_age_s = 0.0
            height, span = baro_alt_m, dt_s
        elif gps_alt_m is not None and math.isfinite(gps_alt_m):
            gap, self._gps_gap_s = self._gps_gap_s, 0.0
            if self.baro_age_s < HEIGHT_TIMEOUT_S:  # the barometer first
                return z_m, vz_m_s, initialised
            height, span = gps_alt_m, (gap if gap < GPS_GAP_MAX_S else GPS_GAP_MAX_S)
        else:
            return z_m, vz_m_s, initialised
        self.age_s = 0.0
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
