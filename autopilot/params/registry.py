"""The parameter registry: the current, validated values of a fixed set of parameters and what changed.

Owns the live values (``ParamRegistry``) and the record of which ones changed
since the control loop last looked. What a parameter is (``ParamDef``) lives
in ``autopilot.params.types``, the on-disk copy in ``autopilot.params.store``,
the wire protocol in ``autopilot.mavlink.param_protocol``. Pure: no sockets, no
asyncio, no MAVLink.

Values are held exactly as they are echoed on MAVLink: float parameters are
rounded to float32 on every store (a PARAM_SET is echoed with the stored value
and MAVSDK compares the echo bit for bit), int parameters are Python ints.
Bounds are therefore enforced in float32 precision: a value is accepted when
``float32(lo) <= float32(value) <= float32(hi)``, so a client can always set
the limit it was told about, even when the limit is not representable.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable
from dataclasses import dataclass

from autopilot.params.types import NAME_MAX_LEN, ParamDef, ParamValue, is_real, to_float32

log = logging.getLogger(__name__)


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
        for d, default in zip(self._defs, self._defaults):
            self.set(d.name, default)

    def rebase_defaults(self, defaults: dict[str, float]) -> list[str]:
        """New defaults for some parameters (the vehicle file's, before the parameter file is read): a
        parameter still at its old default moves to the new one. One reason per default refused (unknown,
        or outside the parameter's range); those keep theirs."""
        refused = []
        for name, value in defaults.items():
            i = self._index.get(name)
            if i is None:
                refused.append(f"{name}: unknown parameter")
                continue
            d = self._defs[i]
            reason = self._check(d, value)
            if reason:
                refused.append(f"{name} default {value!r} from the vehicle: {reason}; {self._defaults[i]} kept")
                continue
            new = self._canonical(d, value)
            old = self._defaults[i]
            self._defaults = self._defaults[:i] + (new,) + self._defaults[i + 1:]
            if self._values[i] == old:
                self.set(name, new)
        return refused

    @staticmethod
    def _check(d: ParamDef, value: object) -> str:
        if not is_real(value):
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

    # -- for the parameter file (autopilot/params/store.py) ----------------------------
    def non_default(self) -> dict[str, ParamValue]:
        return {d.name: v for d, v, dv in zip(self._defs, self._values, self._defaults) if v != dv}
