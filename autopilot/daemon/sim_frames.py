"""Which decoded plant frames may drive the loop: MAVLink 1, signed MAVLink 2, and the policy for each.

Our SITL sends unsigned MAVLink 2; third-party simulators may send MAVLink 1
(the decoders read it: autopilot/mavlink/codec.py) or sign their frames.
The hot path calls ``FramePolicy.admit`` only for a frame that is not plain
unsigned MAVLink 2 (its first byte is not 0xFD or its incompat flags are
set), so our own plant's samples pay one comparison.

- MAVLink 1: admitted; said once in the log, since the daemon answers in
  MAVLink 2 (which PX4's simulators, Gazebo's mavlink_interface and
  RotorPy's bridge all read).
- Signed, no key (``--signing-key`` not given): admitted with the 13-byte
  signature ignored, said once: the sim link is a loopback link to a plant
  we start ourselves, and PX4 does not check the simulator's signatures
  either.
- Signed, with a key: the tag is checked (``signature_ok``); a frame whose
  tag is wrong is rejected on the link, counted under "bad signature from
  the plant" and logged at a bounded rate (MavLink.reject). No replay check:
  the plant's samples carry their own simulated time, which the IMU watch
  already refuses to see go backwards (autopilot/daemon/imu_watch.py).
"""

from __future__ import annotations

import logging

from autopilot.mavlink.codec import MAGIC_V1, is_signed, signature_ok
from autopilot.mavlink.link import MavLink

log = logging.getLogger(__name__)


class FramePolicy:
    def __init__(self, link: MavLink, key: bytes | None) -> None:
        self.link = link
        self.key = key
        self.mavlink1 = 0
        self.signed = 0
        self._said_v1 = self._said_signed = False

    def admit(self, frame: bytes) -> bool:
        """True if the decoded ``frame`` may be used; False (rejected, counted, logged) if not."""
        if frame[0] == MAGIC_V1:
            self.mavlink1 += 1
            if not self._said_v1:
                self._said_v1 = True
                log.info("sim link: the plant sends MAVLink 1; read as such, answered in MAVLink 2")
            return True
        if not is_signed(frame):
            return True
        self.signed += 1
        if self.key is None:
            if not self._said_signed:
                self._said_signed = True
                log.warning("sim link: the plant signs its frames and no signing key is set: "
                            "signatures ignored")
            return True
        if signature_ok(frame, self.key):
            return True
        self.link.reject("bad signature from the plant")
        return False
