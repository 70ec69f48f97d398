"""The pre-arm checks: why arming would be refused now (PX4's arming checks, the few this vehicle has).

Fresh IMU data (COM_ARM_IMU_T), the tilt estimate aligned (PX4 waits for its EKF's tilt alignment), tilt within
COM_ARM_TILT, no failsafe standing, and in OFFBOARD a setpoint
stream already flowing. The refusal text goes to the ground station as the COMMAND_ACK's STATUSTEXT and into
SYS_STATUS's pre-arm health.
"""

from __future__ import annotations

import math

from autopilot.commander.config import CommanderConfig
from autopilot.core.frames import Quat, tilt_rad


def arming_refusal(cfg: CommanderConfig, imu_fresh: bool, q: Quat, failsafe: str, offboard_without_stream: bool,
                   tilt_aligned: bool) -> str:
    """Why arming would be refused ("" = the checks pass)."""
    if not imu_fresh:
        return "Arming denied: no fresh IMU data"
    if not tilt_aligned:
        return "Arming denied: attitude estimate not aligned"
    tilt = tilt_rad(q)
    if tilt > cfg.arm_tilt_max_rad:
        return f"Arming denied: tilted {math.degrees(tilt):.0f} deg"
    if failsafe:
        return f"Arming denied: failsafe ({failsafe})"
    if offboard_without_stream:
        return "Arming denied: no offboard setpoints"
    return ""
