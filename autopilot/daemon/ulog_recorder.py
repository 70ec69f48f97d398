"""The daemon's ULog: one file per arming, ``<log-dir>/log_<n>_<date>.ulg``, as PX4's logger with SDLOG_MODE 0.

A file opens when the vehicle arms (at the first control step armed, or at the STATUSTEXT that says so,
whichever comes first) with the parameters' values at that moment in its definitions, and closes at the
first flush after disarming, so the "Disarmed" text is in it. SDLOG_MODE set to -1 in flight ends the file
at once; set back to 0 it starts a new one (benchmarks/bench_ulog.py compares the two within one flight).
Meanwhile every control step's topics (autopilot/daemon/ulog_topics.py), every parameter change (a P
message at the step it took effect), every STATUSTEXT (an L message at its level) and the plant's battery
reports go in. SDLOG_MODE -1 writes nothing.

Off the control step, as the CSV flight record: ``record_step`` runs after the actuator reply is on the
wire and only packs bytes (``StepPacker``, one ``struct.pack``); the tick's flush writes them at most once a
second (autopilot/daemon/ground_loop.py) and on close. Whole messages per write: a file cut by SIGKILL reads
up to its last flush.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

from autopilot.commander.commander import Commander
from autopilot.core.flight_core import CoreOutput
from autopilot.core.rate_control import AdrcRateController
from autopilot.daemon import ulog_file as ulog
from autopilot.daemon import ulog_topics as topics
from autopilot.mavlink.codec import HilSensor
from autopilot.mavlink.sensor_telemetry import BatteryReport
from autopilot.params.registry import ParamRegistry

log = logging.getLogger(__name__)
STATUS_PERIOD_US = 500_000  # vehicle_status and vehicle_land_detected at 2 Hz, and at once on a change
SYS_NAME = "ADRC acro autopilot"
VER_SW_RELEASE = (1 << 24) | (15 << 16) | 0xFF  # the PX4 1.15 release we present as (telemetry's AUTOPILOT_VERSION)
_NAME = re.compile(r"log_(\d+)_.*\.ulg$")


def next_log_path(log_dir: Path, now_utc: datetime) -> Path:
    """``log_<n>_<date>.ulg`` with n one past the highest already in ``log_dir`` (PX4 numbers its logs too)."""
    used = [int(m.group(1)) for p in log_dir.glob("log_*.ulg") if (m := _NAME.match(p.name))]
    return log_dir / f"log_{max(used, default=0) + 1}_{now_utc.strftime('%Y-%m-%d-%H-%M-%S')}.ulg"


class UlogRecorder:
    """``clock_utc`` names the files (the only wall-clock read: times inside are sensor time)."""

    def __init__(self, log_dir: Path, params: ParamRegistry, commander: Commander,
                 clock_utc: Callable[[], datetime] = lambda: datetime.now(UTC)) -> None:
        self.log_dir = log_dir
        self.params = params
        self.cmd = commander
        self._clock_utc = clock_utc
        self._packer = topics.StepPacker()
        self.file: ulog.UlogFile | None = None
        self._closing = False
        self._param_values: dict[str, float] = {}
        self._param_version = -1
        self._last_t_us = -1
        self._status_key: tuple[object, ...] = ()
        self._status_due_us = 0
        self._armed_us = 0
        self._flip_rot = [0.0, 0.0, 0.0]
        self._in_flip = False

    # -- the file ---------------------------------------------------------------------------------------------
    def _now_us(self) -> int:
        t = self.cmd.sensor_time_s
        return round(t * 1e6) if t is not None else 0

    def _open(self, t_us: int) -> None:
        if self.file is not None:  # re-armed before the last file's closing flush
            self._closing = True
            self.flush()
        if self.params.get("SDLOG_MODE") < 0:
            return
        path = next_log_path(self.log_dir, self._clock_utc())
        values = self.params.values()
        kinds = {d.name: d.kind for d in self.params.defs}
        info = [ulog.info_string("sys_name", SYS_NAME), ulog.info_string("ver_hw", "SITL"),
                ulog.info_string("ver_sw", "adrc-acro"), ulog.info_uint32("ver_sw_release", VER_SW_RELEASE),
                ulog.info_string("sys_os_name", "Linux"), ulog.info_int32("time_ref_utc", 0)]
        params = [ulog.parameter(n, float(v), ulog.PARAM_INT if kinds[n] == "int" else ulog.PARAM_FLOAT)
                  for n, v in values.items()]
        try:
            self.file = ulog.UlogFile(path, ulog.definitions(t_us, info, topics.ALL_TOPICS, params))
        except OSError as exc:
            log.error("ULog: cannot write %s: %s", path, exc)
            self.file = None
            return
        self._param_values = {n: float(v) for n, v in values.items()}
        self._param_version = self.params.version
        self._closing = False
        self._armed_us = t_us
        self._status_key = ()
        self._last_t_us = -1
        self._in_flip = False
        log.info("ULog: %s", path)

    def flush(self) -> None:
        """The tick's once-a-second write; the file of a disarmed vehicle closes here."""
        f = self.file
        if f is None:
            return
        try:
            if self._closing:
                f.close()
                self.file = None
            else:
                f.flush()
        except OSError as exc:
            log.error("ULog: write to %s failed: %s; logging stops", f.path, exc)
            self.file = None

    def close(self) -> None:
        self._closing = True
        self.flush()

    # -- what goes in -----------------------------------------------------------------------------------------
    def message(self, severity: int, text: str) -> None:
        """A STATUSTEXT as said on the links."""
        if self.file is not None and self.params.version != self._param_version:
            self._param_changes(self.file)  # a change not yet stepped (SDLOG_MODE -1 ends the file before the text)
        if (self.file is None or self._closing) and self.cmd.armed:  # armed (again): this text opens the file
            self._open(self._now_us())
        if self.file is not None and not (self._closing and self.params.get("SDLOG_MODE") < 0):
            self.file.write(ulog.logging(severity, self._now_us(), text))
            if not self.cmd.armed:
                self._closing = True  # disarmed: an arming before the next control step gets a file of its own

    def battery(self, b: BatteryReport) -> None:
        if self.file is not None and not self._closing:
            self.file.write(topics.BATTERY_STATUS.data(b.time_usec, True, b.voltage_v, b.current_a,
                                                       b.discharged_mah, b.remaining, b.cells))

    def record_step(self, hs: HilSensor, out: CoreOutput, motors: tuple[float, float, float, float]) -> None:
        """After one control step's answer went out: its topics, packed."""
        c = self.cmd
        f = self.file
        if f is None or self._closing:
            if not c.armed:
                return
            self._open(hs.time_usec)
            f = self.file
            if f is None:
                return
        t_us = hs.time_usec
        if t_us <= self._last_t_us:
            return  # a resent sample: logged once
        dt_us = t_us - self._last_t_us if self._last_t_us >= 0 else 0
        self._last_t_us = t_us
        if self.params.version != self._param_version:
            self._param_changes(f)
        core = c.core
        ctrl = core.controller
        g = core.rate_loop_gyro_rad_s
        if isinstance(ctrl, AdrcRateController):
            eso = ctrl.eso
            omega_hat = eso.rate_hat
            s = topics.sliding_variable(out.q_est, eso.rate_ahead_rad_s if eso.predicts_rate else g, out.q_d,
                                        out.rate_d_rad_s, ctrl.gains.rho_1_s)
        else:
            omega_hat = s = topics.NAN3
        alloc = out.allocation
        f.write(self._packer.pack(t_us, dt_us, g, out.rate_d_rad_s, alloc.thrust_n / c.cfg.limits.thrust_max_n,
                                  out.q_est, out.q_d, motors, hs.gyro, hs.acc, out.z_m, out.vz_m_s, out.zeta_hat_nm,
                                  omega_hat, s, out.torque_cmd_nm, alloc.torque_nm, alloc.saturated))
        self._flip(f, t_us, dt_us * 1e-6, g)
        self._status(f, t_us)
        if not c.armed:
            self._closing = True  # the disarming step is the last; the file closes at the next flush

    def _flip(self, f: ulog.UlogFile, t_us: int, dt_s: float, g: tuple[float, float, float]) -> None:
        phase = self.cmd.flip_phase
        if phase is None:
            if self._in_flip:  # the flip ended: one sample saying so
                self._in_flip = False
                f.write(topics.FLIP_STATUS.data(t_us, -1, *self._flip_rot))
            return
        r = self._flip_rot
        if not self._in_flip:
            self._in_flip = True
            r[0] = r[1] = r[2] = 0.0
        r[0] += g[0] * dt_s
        r[1] += g[1] * dt_s
        r[2] += g[2] * dt_s
        f.write(topics.FLIP_STATUS.data(t_us, int(phase), *r))

    def _status(self, f: ulog.UlogFile, t_us: int) -> None:
        c = self.cmd
        key = (c.armed, c.mode, bool(c.failsafe), c.landed)
        if key == self._status_key and t_us < self._status_due_us:
            return
        self._status_key = key
        self._status_due_us = t_us + STATUS_PERIOD_US
        armed, mode, failsafe, landed = key
        f.write(topics.VEHICLE_STATUS.data(
            t_us, self._armed_us, topics.ARMING_STATE_ARMED if armed else topics.ARMING_STATE_DISARMED,
            topics.NAV_STATE.get(mode, 0), failsafe, topics.VEHICLE_TYPE_ROTARY_WING))
        f.write(topics.VEHICLE_LAND_DETECTED.data(t_us, landed, landed, landed))

    def _param_changes(self, f: ulog.UlogFile) -> None:
        self._param_version = self.params.version
        kinds = {d.name: d.kind for d in self.params.defs}
        for name, v in self.params.values().items():
            value = float(v)
            if self._param_values.get(name) != value:
                self._param_values[name] = value
                f.write(ulog.parameter(name, value, ulog.PARAM_INT if kinds[name] == "int" else ulog.PARAM_FLOAT))
        if self.params.get("SDLOG_MODE") < 0:
            self._closing = True  # logging turned off in flight: this file ends with the change
