"""The pack the motors run on: open-circuit voltage from the charge, sag I R, charge drained by the current.

A LiPo pack of ``cells`` in series (autopilot/core/vehicle.py BatterySpec):

    V = cells * OCV(charge) - I R        terminal voltage under the pack current I, V
    d(charge)/dt = -I / (3600 C)         C the capacity in Ah, charge in [0, 1]

OCV is a resting LiPo cell's voltage against its state of charge, piecewise linear between the points
of the LiPo voltage chart that RC packs are checked against (blog.ampow.com/lipo-voltage-chart, every
10 %): 4.20 V full, 3.84 V at half charge (the 3.8-3.85 V "storage" charge), 3.27 V empty (the chart's
rested voltage of a cell run down to 3.0 V under load; rctalk.com "LiPo battery voltage capacity
relation" discusses the chart and both end points). Below 10 % the curve falls off its knee.

The rotor speed at command 1 scales with the terminal voltage against ``V_RATED_PER_CELL_V`` (3.7 V,
the nominal LiPo cell, at which motor thrust tables are quoted): ``Vehicle.rotor_speed_max_rad_s`` is
the top speed on a nominal pack, a full pack at rest lifts it by 4.20/3.7 and sag and discharge lower it
(sitl/plant/motor.py applies it). The model has no RC polarisation: the sag follows the current at once.

Pure, plain floats; no state of its own: the charge and the last pack current are in ``PlantState``.
"""

from __future__ import annotations

from autopilot.core.vehicle import BatterySpec

V_RATED_PER_CELL_V = 3.7  # nominal LiPo cell: the voltage rotor_speed_max_rad_s is rated at
# Resting cell voltage at 0 %, 10 %, ..., 100 % charge (LiPo voltage chart, blog.ampow.com).
OCV_PER_CELL_V: tuple[float, ...] = (3.27, 3.69, 3.73, 3.77, 3.80, 3.84, 3.87, 3.95, 4.02, 4.11, 4.20)
_STEPS = len(OCV_PER_CELL_V) - 1
_AS_PER_AH = 3600.0


def ocv_per_cell_v(charge: float) -> float:
    """A resting cell's voltage at ``charge`` (clipped to [0, 1]), interpolated in the chart."""
    if not charge > 0.0:  # NaN as empty
        return OCV_PER_CELL_V[0]
    if charge >= 1.0:
        return OCV_PER_CELL_V[-1]
    x = charge * _STEPS
    i = int(x)
    lo = OCV_PER_CELL_V[i]
    return lo + (x - i) * (OCV_PER_CELL_V[i + 1] - lo)


class Pack:
    """A BatterySpec as the plant's constants (a pack of ``cells`` > 0)."""

    __slots__ = ("cells", "r_ohm", "inv_charge_as", "charge_start", "v_rated")

    def __init__(self, spec: BatterySpec) -> None:
        # BatterySpec checks capacity_ah > 0 for a pack of cells > 0 (autopilot/core/vehicle.py).
        self.cells = float(spec.cells)
        self.r_ohm = float(spec.internal_resistance_ohm)
        self.inv_charge_as = 1.0 / (spec.capacity_ah * _AS_PER_AH)
        self.charge_start = float(spec.charge_start)
        self.v_rated = V_RATED_PER_CELL_V * spec.cells

    def open_circuit_v(self, charge: float) -> float:
        return self.cells * ocv_per_cell_v(charge)

    def terminal_v(self, charge: float, current_a: float) -> float:
        """The pack's voltage under ``current_a`` (never below 0 V: a pack shorted past its limit)."""
        v = self.cells * ocv_per_cell_v(charge) - current_a * self.r_ohm
        return v if v > 0.0 else 0.0

    def drained(self, charge: float, current_a: float, dt_s: float) -> float:
        """The charge after ``current_a`` flowed for ``dt_s`` (clipped to [0, 1]: regeneration tops it up)."""
        c = charge - current_a * dt_s * self.inv_charge_as
        return 0.0 if c < 0.0 else (1.0 if c > 1.0 else c)

    def steady_current_a(self, charge: float, power_at_rated_w: float) -> float:
        """The pack current I that carries a load drawing I V = ``power_at_rated_w`` at every voltage
        (a duty-cycled motor whose speed the voltage sets): the smaller root of R I^2 - E I + P = 0."""
        e = self.open_circuit_v(charge)
        r = self.r_ohm
        if r <= 0.0:
            return power_at_rated_w / e
        disc = e * e - 4.0 * r * power_at_rated_w
        return (e - (disc if disc > 0.0 else 0.0) ** 0.5) / (2.0 * r)


def pack_from(spec: BatterySpec) -> Pack | None:
    """The plant's pack, or None for ``cells`` 0: an ideal supply (no sag, the top speed fixed)."""
    return Pack(spec) if spec.cells > 0 else None
