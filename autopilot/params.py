"""The parameter registry: definitions with metadata, validated live values, persistence.

Owns what a parameter *is* (``ParamDef``: name, default, bounds, unit, kind), the
current values (``ParamRegistry``), the record of which ones changed since the
control loop last looked, and the on-disk copy of the non-default values.
Pure: no sockets, no asyncio, no MAVLink; the wire protocol lives in
``autopilot.param_service``.

Values are held exactly as they are echoed on MAVLink: float parameters are
rounded to float32 on every store (a PARAM_SET is echoed with the stored value
and MAVSDK compares the echo bit for bit), int parameters are Python ints.
Bounds are therefore enforced in float32 precision: a value is accepted when
``float32(lo) <= float32(value) <= float32(hi)``, so a client can always set
the limit it was told about, even when the limit is not representable.

Persistence format: YAML mapping ``NAME: value`` of the values that differ from
their defaults (as PX4 does), so a changed default in a new release reaches
every parameter the user never touched.
"""

from __future__ import annotations

import contextlib
import logging
import math
import numbers
import os
import re
import struct
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import yaml

log = logging.getLogger(__name__)

ParamValue = float | int

NAME_MAX_LEN = 16  # MAVLink param_id is char[16], no terminator needed at 16
INT_ABS_MAX = 2**22  # int params are sent bytewise in a float; beyond this some patterns are signalling NaNs,
#                      which CPython quiets when converting float32 -> double, silently changing the bits
_NAME_RE = re.compile(r"[A-Z][A-Z0-9_]*\Z")
_KINDS = ("float", "int")
_F32 = struct.Struct("<f")


def to_float32(x: float) -> float:
    """Round to the nearest float32 (raises OverflowError beyond float32 range)."""
    return float(_F32.unpack(_F32.pack(x))[0])


def _is_real(x: object) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


@dataclass(frozen=True)
class ParamDef:
    """One parameter's metadata; invalid definitions fail at import, not in flight."""

    name: str
    default: float
    lo: float
    hi: float
    unit: str
    description: str
    kind: str = "float"  # "float" -> MAV_PARAM_TYPE_REAL32, "int" -> MAV_PARAM_TYPE_INT32

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME_RE.match(self.name) or len(self.name) > NAME_MAX_LEN:
            raise ValueError(f"param name {self.name!r}: must be UPPER_SNAKE and at most {NAME_MAX_LEN} characters")
        where = f"param {self.name}"
        if self.kind not in _KINDS:
            raise ValueError(f"{where}: kind must be one of {_KINDS}, got {self.kind!r}")
        for field in ("default", "lo", "hi"):
            v = getattr(self, field)
            if not _is_real(v) or not math.isfinite(v):
                raise ValueError(f"{where}: {field} must be a finite number, got {v!r}")
            if self.kind == "int" and (not float(v).is_integer() or abs(v) > INT_ABS_MAX):
                raise ValueError(f"{where}: {field} must be an integer within +-{INT_ABS_MAX}, got {v!r}")
            if self.kind == "float" and abs(v) > 3.4e38:
                raise ValueError(f"{where}: {field} {v!r} is beyond float32 range")
        if not self.lo <= self.default <= self.hi:
            raise ValueError(f"{where}: default {self.default} outside [{self.lo}, {self.hi}]")
        if not isinstance(self.unit, str) or not self.unit:
            raise ValueError(f"{where}: unit must be a non-empty string (use 'norm' or 'enum' if dimensionless)")
        if not isinstance(self.description, str) or not self.description.strip() or "\n" in self.description:
            raise ValueError(f"{where}: description must be one non-empty line")


@dataclass(frozen=True)
class SetResult:
    """Outcome of ``ParamRegistry.set``: ``value`` is what is stored now (None for an unknown name)."""

    ok: bool
    name: str
    value: ParamValue | None
    reason: str = ""  # short enough for a STATUSTEXT (<= 50 chars) when the name is <= 16
    changed: bool = False  # accepted and different from the previous value


def _printable(name: str) -> str:
    return "".join(c if " " <= c <= "~" else "?" for c in name[:NAME_MAX_LEN])


class ParamRegistry:
    """Current values of a fixed set of parameters, validated on every store."""

    def __init__(self, defs: Iterable[ParamDef]) -> None:
        self._defs: tuple[ParamDef, ...] = tuple(defs)
        self._index: dict[str, int] = {}
        for i, d in enumerate(self._defs):
            if d.name in self._index:
                raise ValueError(f"param {d.name}: defined twice")
            self._index[d.name] = i
        if len(self._defs) >= 0xFFFF:  # param_index is uint16 and 65535 is PX4's _HASH_CHECK marker
            raise ValueError("too many parameters for the MAVLink parameter protocol")
        self._defaults: tuple[ParamValue, ...] = tuple(self._canonical(d, d.default) for d in self._defs)
        self._values: list[ParamValue] = list(self._defaults)
        self._pending: dict[str, None] = {}  # insertion-ordered set of names changed since take_changes()
        self.version = 0  # +1 on every change, so consumers rebuild typed configs only when needed

    # -- lookup -----------------------------------------------------------
    @property
    def count(self) -> int:
        return len(self._defs)

    @property
    def defs(self) -> tuple[ParamDef, ...]:
        return self._defs

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self._defs)

    def index_of(self, name: str) -> int:
        """Index in definition order (the MAVLink param_index); KeyError if unknown."""
        return self._index[name]

    def definition(self, name: str) -> ParamDef:
        return self._defs[self._index[name]]

    def get(self, name: str) -> ParamValue:
        """Current value (the new one immediately after an accepted set); KeyError if unknown."""
        return self._values[self._index[name]]

    def default_of(self, name: str) -> ParamValue:
        return self._defaults[self._index[name]]

    def values(self) -> dict[str, ParamValue]:
        """Snapshot of all values in definition order."""
        return {d.name: v for d, v in zip(self._defs, self._values)}

    # -- changes ----------------------------------------------------------
    def set(self, name: str, value: object) -> SetResult:
        """Validate and store; never raises on bad input, the result says why it was refused."""
        i = self._index.get(name) if isinstance(name, str) else None
        if i is None:
            shown = _printable(name) if isinstance(name, str) else repr(name)[:NAME_MAX_LEN]
            return SetResult(False, str(name), None, f"{shown}: unknown parameter")
        d = self._defs[i]
        current = self._values[i]
        reason = self._check(d, value)
        if reason:
            return SetResult(False, name, current, f"{name}: {reason}")
        new = self._canonical(d, value)  # type: ignore[arg-type]  # _check proved it a finite real
        if new == current:
            return SetResult(True, name, current)
        self._values[i] = new
        self._pending[name] = None
        self.version += 1
        log.info("param %s: %s -> %s", name, current, new)
        return SetResult(True, name, new, changed=True)

    def pending(self) -> tuple[str, ...]:
        """Names changed since the last ``take_changes()``, without clearing them."""
        return tuple(self._pending)

    def take_changes(self) -> tuple[str, ...]:
        """Names changed since the last call, then forget them: call once per control step."""
        changed = tuple(self._pending)
        self._pending.clear()
        return changed

    def reset_to_defaults(self) -> None:
        for d in self._defs:
            self.set(d.name, d.default)

    @staticmethod
    def _check(d: ParamDef, value: object) -> str:
        if not _is_real(value):
            return f"{type(value).__name__} is not a number"
        try:
            v = float(value)  # type: ignore[arg-type]  # numbers.Real converts
        except OverflowError:  # an int beyond double range
            return "value beyond float range"
        if not math.isfinite(v):
            return f"{v} is not finite"
        if d.kind == "int":
            if not v.is_integer():
                return f"{v:.6g} is not an integer"
            lo, hi = d.lo, d.hi
        else:
            try:
                v = to_float32(v)
            except OverflowError:
                return f"{v:.6g} beyond float32 range"
            lo, hi = to_float32(d.lo), to_float32(d.hi)
        if v < lo:
            return f"{v:.6g} < min {d.lo:g}"
        if v > hi:
            return f"{v:.6g} > max {d.hi:g}"
        return ""

    @staticmethod
    def _canonical(d: ParamDef, value: float) -> ParamValue:
        v = float(value)  # exact for every value _check accepts (ints are within +-2**22)
        return int(v) if d.kind == "int" else to_float32(v)

    # -- persistence ------------------------------------------------------
    def non_default(self) -> dict[str, ParamValue]:
        return {d.name: v for d, v, dv in zip(self._defs, self._values, self._defaults) if v != dv}

    @staticmethod
    def _shortest(v: ParamValue) -> ParamValue:
        """The shortest decimal that is the same float32, so the file says 41.1, not 41.099998474121094."""
        if isinstance(v, int):
            return v
        for digits in range(1, 10):  # 9 significant digits always identify a float32
            short = float(f"{v:.{digits}g}")
            if to_float32(short) == v:
                return short
        return v

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the non-default values atomically; raises OSError (the old file is then intact).

        Takes a snapshot first, so it may run in a worker thread while the loop keeps setting values.
        """
        data = {name: self._shortest(v) for name, v in self.non_default().items()}
        target = Path(path)
        text = "# Parameters that differ from their defaults; written by the autopilot.\n"
        text += yaml.safe_dump(data, sort_keys=False, default_flow_style=False) if data else "{}\n"
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())  # data on disk before the rename makes it visible
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
        _fsync_dir(target.parent)  # makes the rename itself durable

    def load(self, path: str | os.PathLike[str]) -> list[str]:
        """Replace the values with defaults plus the file's; return (and log) warnings, never raise.

        A missing file means defaults. Unknown names and invalid values are skipped. An unparseable
        file is moved aside to ``<path>.corrupt-<n>`` so it is kept for inspection but not re-read.
        """
        self.reset_to_defaults()
        p = Path(path)
        warnings: list[str] = []
        try:
            raw = p.read_bytes()
        except FileNotFoundError:
            log.info("%s: no parameter file, using defaults", p)
            return warnings
        except OSError as exc:
            return _warn(warnings, f"{p}: cannot read ({exc.strerror or exc}); using defaults")
        try:
            data = yaml.safe_load(raw.decode("utf-8"))
            if data is None:
                data = {}
            if not isinstance(data, dict):
                raise ValueError(f"expected a mapping, got {type(data).__name__}")
        except Exception as exc:  # any parser failure (YAMLError, UnicodeError, RecursionError...) is corruption
            first_line = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            return _warn(warnings, f"{p}: corrupt ({first_line}); {_move_aside(p)}; using defaults")
        for key, value in data.items():
            if not isinstance(key, str) or key not in self._index:
                _warn(warnings, f"{p}: {key!r}: unknown parameter, ignored")
                continue
            result = self.set(key, value)
            if not result.ok:
                _warn(warnings, f"{p}: {result.reason}; keeping {result.value}")
        return warnings


def _warn(warnings: list[str], message: str) -> list[str]:
    log.warning("%s", message)
    warnings.append(message)
    return warnings


def _move_aside(p: Path) -> str:
    n = 1
    while True:
        dest = p.with_name(f"{p.name}.corrupt-{n}")
        if not dest.exists():
            break
        n += 1
    try:
        os.rename(p, dest)
    except OSError as exc:
        return f"could not move it aside ({exc.strerror or exc})"
    return f"moved to {dest}"


def _fsync_dir(directory: Path) -> None:
    with contextlib.suppress(OSError):  # some platforms cannot open a directory; the replace is atomic anyway
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
