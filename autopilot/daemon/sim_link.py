"""The sim link's hot path: one HIL_SENSOR in, one control step, one HIL_ACTUATOR_CONTROLS out.

Runs inside the datagram callback, so nothing waits on the event loop
between IMU-in and actuator-out (PX4 triggers its rate loop on gyro data the
same way); once the answer is sent, the daemon's ground work for the step
runs (GroundLoop.after_step). The two hot messages use the bare struct codec in
autopilot/mavlink/codec.py, MAVLink 1 or 2, signed or not (the policy for the unusual ones:
autopilot/daemon/sim_frames.py); anything else on the link goes through pymavlink, and a HIL_SENSOR that
only pymavlink can read is rejected with a reason rather than dropped unseen. The transport is UDP or a
TCP stream reframed into one frame per call (autopilot/mavlink/tcp_link.py): the code here sees datagrams.
Non-finite sensor values never reach the core: the core refuses the sample
and the last valid motor command is held for that step (zero when disarmed).

What is fused is what the sample's ``fields_updated`` says it carries, as PX4's simulator module
publishes only the flagged sensors: no gyro flags, no control step (the rate loop runs on gyro data;
the last command is held and the sample rejected with the reason); no accel flags, the last accelerometer
reading is used again; the barometer only when its bits are set. HIL_GPS (its altitude, a 3D fix) is the
height source when no barometer is: the fix goes to the next step once (``height_source``).
"""

from __future__ import annotations

import fcntl
import logging
import math
import select
import struct
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from autopilot.commander.commander import Commander
from autopilot.core.atmosphere import isa_altitude_m
from autopilot.core.flight_core import CoreOutput, ImuInput
from autopilot.daemon.flight_log import FlightLog
from autopilot.daemon.imu_watch import ImuWatch, Verdict
from autopilot.daemon.sim_frames import FramePolicy
from autopilot.daemon.step_timing import NO_WAIT, StepTimes
from autopilot.mavlink import codec as mavlink_fast
from autopilot.mavlink.command_handler import COMPONENT_ID, SYSTEM_ID
from autopilot.mavlink.link import FrameTransport, MavLink

log = logging.getLogger(__name__)
PRESSURE_ALT_BIT = 1 << 11
ABS_PRESSURE_BIT = 1 << 9
ACCEL_BITS = 0b111  # HIL_SENSOR_UPDATED_XACC | YACC | ZACC
GYRO_BITS = 0b111 << 3  # XGYRO | YGYRO | ZGYRO
GPS_FIX_3D = 3
GPS_ALT_MIN_M, GPS_ALT_MAX_M = -1000.0, 20_000.0  # AMSL: the Dead Sea to above any multirotor
ARMED_FLAG = 128
CUSTOM_MODE_FLAG = 1
LOCKSTEP_FLAG = 1
SIOCGSTAMPNS = 0x8907  # Linux: kernel receive time of the last datagram read from a socket
ZERO_CONTROLS = (0.0,) * 16
RAD_S_PER_RPM = 2.0 * math.pi / 60.0
RPM_MAX = 200_000  # beyond any hobby motor (a 2212 at 16.8 V is ~15,000 rpm): a larger report is not a rotor
Rotors = tuple[float, float, float, float]
# After a step's answer is on the wire: (sample, output, motors sent, rotor rad/s of this sample or None).
StepHook = Callable[[mavlink_fast.HilSensor, CoreOutput, Rotors, Rotors | None], None]


def baro_altitude_m(hs: mavlink_fast.HilSensor) -> float | None:
    if hs.fields_updated & PRESSURE_ALT_BIT and math.isfinite(hs.pressure_alt):
        return hs.pressure_alt
    if hs.fields_updated & ABS_PRESSURE_BIT and math.isfinite(hs.abs_pressure) and hs.abs_pressure > 0:
        return isa_altitude_m(hs.abs_pressure)
    return None


class SampleWaiting:
    """Is an IMU sample waiting in the sim socket? (A poll; False until the socket is attached.)"""

    def __init__(self) -> None:
        self._poll: select.poll | None = None
        self._buffered: Callable[[], bool] | None = None

    def attach(self, fileno: int, buffered: Callable[[], bool] | None = None) -> None:
        """Watch ``fileno`` (again after a TCP reconnect); ``buffered`` says samples already read from a
        stream wait their turn (autopilot/mavlink/tcp_link.py frames_waiting)."""
        self._poll = select.poll()
        if fileno >= 0:
            self._poll.register(fileno, select.POLLIN)
        self._buffered = buffered

    def __call__(self) -> bool:
        if self._buffered is not None and self._buffered():
            return True
        return self._poll is not None and bool(self._poll.poll(0))


class SimStepper:
    """The plant's samples in, the actuator replies out. ``before_step`` applies pending parameter changes at
    the step boundary; ``after_step`` is the step's ground work; ``took_behind()`` says (once) whether this
    step's sample waited for ground work to end. ``clock`` is the wall clock (monotonic) the link timers read.
    ``on_stepped`` gets each step once its answer is out (the ULog, the vibration metric); ``on_message`` each
    other message the plant sends (its BATTERY_STATUS)."""

    def __init__(self, commander: Commander, link: MavLink, flight_log: FlightLog, before_step: Callable[[], None],
                 after_step: Callable[[], None], took_behind: Callable[[], bool],
                 clock: Callable[[], float] = time.monotonic, signing_key: bytes | None = None,
                 on_stepped: StepHook | None = None, on_message: Callable[[Any], None] | None = None) -> None:
        self._on_stepped = on_stepped
        self._on_message = on_message
        self._clock = clock
        self._before_step = before_step
        self._after_step = after_step
        self._took_behind = took_behind
        self.cmd = commander
        self.link = link
        self.flight_log = flight_log
        self.transport: FrameTransport | None = None
        self.frames = FramePolicy(link, signing_key)
        self.peer: tuple[str, int] | None = None
        self.steps = 0
        self.times = StepTimes()
        self._fd: int | None = None
        self._seq = 0
        self._last_motors = (0.0, 0.0, 0.0, 0.0)
        self._last_time_usec = -1
        self._peer_seen = -1e9
        self._last_frame: bytes | None = None
        self.duplicates = 0
        self._esc: tuple[int, tuple[float, float, float, float]] | None = None  # (time_usec, rad/s) last ESC_STATUS
        self.imu_watch = ImuWatch(commander.cfg.dt_nominal_s)
        self._last_acc: tuple[float, float, float] | None = None  # for a sample without the accel bits
        self._gps_alt_m: float | None = None  # a HIL_GPS fix not yet given to a step
        self._gps_time_usec = -1
        self.gps_fixes = 0

    def on_datagram(self, data: bytes, addr: tuple[str, int]) -> None:
        t0 = time.perf_counter_ns()
        hs = mavlink_fast.decode_hil_sensor(data)
        if hs is not None and (data[0] != mavlink_fast.MAGIC_V2 or data[2]) and not self.frames.admit(data):
            return
        if hs is None:
            esc = mavlink_fast.decode_esc_status(data)
            if esc is not None and (data[2] and not self.frames.admit(data)):
                return
            if esc is not None and addr == self.peer:
                self._on_esc_status(*esc)
                self.link.accept_decoded(data)
                # The first half of a sample (the SITL sends it just before the HIL_SENSOR): the plant is there.
                # After our own stall it may be the first datagram read, and a watchdog tick can run before
                # the HIL_SENSOR behind it is read.
                self._peer_seen = now = self._clock()
                self.cmd.on_imu_sample(now)
                return
            # Heartbeats, HIL_STATE_QUATERNION...: logged and counted; the plant's BATTERY_STATUS to on_message.
            for m in self.link.parse(data):
                if m.get_type() == "HIL_SENSOR":  # e.g. extension fields beyond ours: say so, never drop unseen
                    self.link.reject("HIL_SENSOR the fast path cannot read", f"{len(data)} bytes")
                elif m.get_type() == "HIL_GPS" and addr == self.peer:
                    self._on_hil_gps(m)
                elif self._on_message is not None and addr == self.peer:
                    self._on_message(m)
            return
        if addr != self.peer:
            # Only one plant drives the loop: a sample from anyone else is hostile or stale,
            # unless our plant has gone silent (restarted on a new port).
            quiet = self._clock() - self._peer_seen > self.cmd.cfg.sim_loss_s
            if self.peer is not None and not quiet:
                self.link.reject("HIL_SENSOR not from the plant", f"{addr[0]}:{addr[1]}")
                return
            log.info("sim peer %s:%d", addr[0], addr[1])
            self.peer = addr
        self._peer_seen = now = self._clock()
        self.link.accept_decoded(data)
        verdict = self.imu_watch.classify(hs.time_usec, now, self.cmd.cfg.imu_loss_s)
        if verdict is Verdict.RESENT and self._last_frame is not None:
            # The plant resent a sample (our answer was late or lost): answer again, don't step. The plant is
            # there all the same: after our own stall its resends are what keeps the IMU-lost timer fed.
            self.duplicates += 1
            self.cmd.on_imu_sample(now)
            if self.transport is not None:
                self.transport.send_bytes(self._last_frame, addr)
            return
        if verdict is Verdict.STALE:  # reordered on the way: older than what we stepped, drop it
            self.link.reject("out-of-order HIL_SENSOR")
            return
        self._last_time_usec = hs.time_usec
        behind = self._took_behind()
        wait = NO_WAIT if self.times.full else self._wait_ns(time.time_ns() - (time.perf_counter_ns() - t0))
        self.step(hs, addr, t0, wait, behind)

    def _on_esc_status(self, time_usec: int, index: int, rpm: tuple[int, int, int, int]) -> None:
        """Keep the plant's rotor rpm for the HIL_SENSOR of the same time_usec (the SITL sends it just before)."""
        if index != 0 or not all(0 <= r <= RPM_MAX for r in rpm):
            self.link.reject("ESC_STATUS out of range", f"index {index} rpm {rpm}")
            self._esc = None
            return
        k = RAD_S_PER_RPM
        self._esc = (time_usec, (rpm[0] * k, rpm[1] * k, rpm[2] * k, rpm[3] * k))

    def _on_hil_gps(self, m: Any) -> None:
        """Keep a HIL_GPS fix's altitude for the next step: a 3D fix, in range, its time not going back."""
        alt_m = m.alt * 1e-3
        if m.fix_type < GPS_FIX_3D or not GPS_ALT_MIN_M <= alt_m <= GPS_ALT_MAX_M:
            self.link.reject("HIL_GPS without a usable 3D fix", f"fix {m.fix_type} alt {alt_m:.1f} m")
            return
        if m.time_usec < self._gps_time_usec:
            self.link.reject("out-of-order HIL_GPS")
            return
        self._gps_time_usec = m.time_usec
        self._gps_alt_m = alt_m
        self.gps_fixes += 1

    def _wait_ns(self, t0_wall_ns: int) -> int:
        """How long the sample sat in our socket before its step began: the queueing that load adds."""
        if self._fd is None:
            self._fd = self.transport.socket_fileno() if self.transport is not None else -1
        if self._fd < 0:
            return NO_WAIT
        try:
            sec, nsec = struct.unpack("qq", fcntl.ioctl(self._fd, SIOCGSTAMPNS, bytes(16)))
        except OSError:
            self._fd = -1  # not Linux, or no timestamp: no figure
            return NO_WAIT
        return max(0, t0_wall_ns - (sec * 1_000_000_000 + nsec))

    def step(self, hs: mavlink_fast.HilSensor, addr: tuple[str, int], t0_ns: int = 0, wait_ns: int = NO_WAIT,
             behind: bool = False) -> None:
        self._before_step()
        c = self.cmd
        esc = self._esc
        # Rotor speeds only from the report of this very sample: an older one would steer the motor model.
        rotors = esc[1] if esc is not None and esc[0] == hs.time_usec else None
        flags = hs.fields_updated
        acc = hs.acc if flags & ACCEL_BITS == ACCEL_BITS else self._last_acc
        out: CoreOutput | None = None
        if flags & GYRO_BITS != GYRO_BITS or acc is None:
            self.link.reject("HIL_SENSOR without gyro and accelerometer", f"fields_updated {flags:#x}")
            c.on_imu_sample(self._clock())
        else:
            self._last_acc = acc
            gps, self._gps_alt_m = self._gps_alt_m, None
            out = c.step(ImuInput(hs.gyro, acc, baro_altitude_m(hs), rotors, gps), hs.time_usec * 1e-6,
                         self._clock())
        armed = c.armed
        if not armed:
            motors = (0.0, 0.0, 0.0, 0.0)
        elif out is not None and out.valid:
            motors = out.motor_cmd
        else:
            motors = self._last_motors
            if out is not None:
                self.link.reject("non-finite HIL_SENSOR")
        self._last_motors = motors
        frame = mavlink_fast.encode_hil_actuator_controls(
            self._seq, SYSTEM_ID, COMPONENT_ID, hs.time_usec, (*motors, *ZERO_CONTROLS[4:]),
            CUSTOM_MODE_FLAG | (ARMED_FLAG if armed else 0), LOCKSTEP_FLAG)
        self._seq = (self._seq + 1) & 0xFF
        self._last_frame = frame
        if self.transport is not None:
            self.transport.send_bytes(frame, addr)
        if t0_ns:
            # IMU-in to actuator-out: the logging below happens after the answer is on the wire.
            self.times.record(t0_ns, time.perf_counter_ns() - t0_ns, wait_ns, behind)
        if out is None:  # nothing stepped: nothing to log, but the ground links still get their turn
            self._after_step()
            return
        self.steps += 1
        ref = c.core.reference
        phase = float(c.flip_phase) if c.flip_phase is not None else -1.0
        self.flight_log.append((hs.time_usec * 1e-6, float(c.mode.custom_mode), float(armed), phase,
                                *hs.gyro, *ref.rate_d_rad_s, *out.q_est, *ref.q_d, *out.zeta_hat_nm,
                                *out.torque_cmd_nm, *out.allocation.torque_nm, *motors, out.z_m, out.vz_m_s,
                                out.allocation.thrust_n))
        if self._on_stepped is not None:
            self._on_stepped(hs, out, motors, rotors)
        t_ground = time.perf_counter_ns()
        self._after_step()  # the ground links' work, in the gap before the next sample
        self.times.record_ground(time.perf_counter_ns() - t_ground)

    def motors_off(self) -> None:
        """Shutdown: tell the plant the motors are stopped and we are disarmed."""
        if self.transport is None or self.peer is None:
            return
        frame = mavlink_fast.encode_hil_actuator_controls(self._seq, SYSTEM_ID, COMPONENT_ID, 0, ZERO_CONTROLS, 0,
                                                          LOCKSTEP_FLAG)
        self.transport.send_bytes(frame, self.peer)

    def write_stats(self, json_path: Path, csv_path: Path) -> None:
        """latency.json and step_timing.csv (autopilot/daemon/step_timing.py)."""
        self.times.write(json_path, csv_path, {"steps": self.steps, "duplicates": self.duplicates,
                                               "gps_fixes": self.gps_fixes})
