"""Altitude lost, as the tests, the campaign and the report judge it (sitl/eval/metrics.py, offline.py and the
MAVLink demo's summary, sitl/eval/flight_report.py): from the height at the start of the rotation (eq 14's T1)
to the lowest point until 1 s after the rotation ends, so a flip that sinks can fail its criterion."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from autopilot.core.flip import ALTITUDE_AFTER_ROTATION_S
from sitl.eval.campaign.run import CRITERIA, judge
from sitl.eval.flight_report import summarize
from sitl.eval.metrics import altitude_lost_m
from sitl.eval.offline import run_offline
from sitl.eval.record import COL
from sitl.eval.scenario import Scenario, load_scenario

from core_helpers import SCENARIOS

DT_S = 0.01
T0_S, T1_S, T4_S = 0.5, 1.0, 1.7  # climb starts, rotation starts, rotation ends
CLIMB_M, SINK_M, LATE_SINK_M = 1.0, 0.8, 2.0
ISSUE_RANGE_M = (0.55, 0.75)  # the issue's figure for the paper's flip, from the rotation's start
WEAK_CLIMB_MG = 1.4  # the paper's flip climbs at 1.8 m g; at 1.4 it starts its 0.2 m g rotation too low


def synthetic_flight() -> tuple[np.ndarray, np.ndarray]:
    """Times and NED z of a flip: level at 10 m, climbs 1 m from T0 to T1, sinks 0.8 m by T4 + 0.5 s and holds,
    then sinks 2 m more from T4 + 1.1 s (after the window)."""
    t = np.arange(0.0, 3.5, DT_S)
    alt = np.full_like(t, 10.0)
    climb = (t >= T0_S) & (t < T1_S)
    alt[climb] += CLIMB_M * (t[climb] - T0_S) / (T1_S - T0_S)
    alt[t >= T1_S] = 10.0 + CLIMB_M
    sink = (t >= T1_S) & (t < T4_S + 0.5)
    alt[sink] -= SINK_M * (t[sink] - T1_S) / (T4_S + 0.5 - T1_S)
    alt[t >= T4_S + 0.5] = 10.0 + CLIMB_M - SINK_M
    alt[t >= T4_S + 1.1] -= LATE_SINK_M
    return t, -alt


def test_altitude_lost_runs_from_the_rotation_start_to_the_lowest_point_until_t4_plus_1_s():
    t, z = synthetic_flight()
    window = (T1_S, T4_S + ALTITUDE_AFTER_ROTATION_S)
    assert altitude_lost_m(t, z, window) == pytest.approx(SINK_M, abs=1e-9)
    # Measured from the climb's start, the climb hides the sink (the old reading): nothing lost.
    assert altitude_lost_m(t, z, (T0_S, T4_S + ALTITUDE_AFTER_ROTATION_S)) == 0.0
    # The sink after the window is not the flip's.
    assert altitude_lost_m(t, z, (T1_S, t[-1])) == pytest.approx(SINK_M + LATE_SINK_M, abs=1e-9)


def test_altitude_lost_is_zero_for_a_climb_and_includes_the_window_ends():
    t = np.arange(0.0, 2.0, DT_S)
    assert altitude_lost_m(t, -(10.0 + t), (0.5, 1.5)) == 0.0  # climbing all the way
    z = np.full_like(t, -10.0)
    z[150] = -9.7  # lowest exactly at the window's end, t = 1.5 s
    assert altitude_lost_m(t, z, (0.5, 1.5)) == pytest.approx(0.3)
    assert altitude_lost_m(t, z, (0.5, 1.49)) == 0.0


def phases(t: np.ndarray) -> np.ndarray:
    """The flight record's phase column of the synthetic flight: ELEVATION, INCREASE..DECREASE, HOVER."""
    p = np.full_like(t, -1.0)
    p[(t >= T0_S) & (t < T1_S)] = 0.0
    p[(t >= T1_S) & (t < T4_S)] = 1.0
    p[(t >= T4_S) & (t < T4_S + 0.4)] = 4.0
    p[t >= T4_S + 0.4] = 5.0
    return p


def test_the_mavlink_demos_summary_measures_altitude_lost_as_the_offline_metrics_do():
    t, z = synthetic_flight()
    zeros = np.zeros_like(t)
    truth = {"t": t, "z": z, "wx": zeros, "wy": zeros, "wz": zeros, "qw": np.ones_like(t), "qx": zeros, "qy": zeros,
             "qz": zeros}
    record = {"t_s": t, "phase": phases(t), "wdx": zeros, "wdy": zeros, "wdz": zeros}
    s = summarize(truth, record)
    # The last DECREASE row is one sample before T4; the window ends 1 s after it.
    assert s.altitude_lost_m == pytest.approx(altitude_lost_m(t, z, (T1_S, T4_S - DT_S + 1.0)), abs=1e-9)
    assert s.altitude_lost_m == pytest.approx(SINK_M, abs=1e-9)


# --- the committed flights -----------------------------------------------------------------------------------

@functools.cache
def paper_flip() -> Scenario:
    return load_scenario(SCENARIOS / "paper_double_flip.yaml")


def with_climb(scn: Scenario, thrust_elevation_mg: float) -> Scenario:
    man = dataclasses.replace(scn.spec.maneuver, thrust_elevation_mg=thrust_elevation_mg)
    return dataclasses.replace(scn, spec=dataclasses.replace(scn.spec, maneuver=man))


def criteria(scn: Scenario) -> dict[str, float]:
    c = scn.spec.criteria
    return {name: getattr(c, name) for name in CRITERIA if getattr(c, name) is not None}


@pytest.mark.parametrize("controller", ["adrc", "pid"])
def test_the_papers_double_flip_loses_what_the_issue_measured_and_passes_its_altitude_criterion(controller):
    m = run_offline(paper_flip(), controller, record=False).metrics.as_dict()
    assert ISSUE_RANGE_M[0] <= m["altitude_lost_m"] <= ISSUE_RANGE_M[1]
    assert judge(m, {"altitude_lost_m": criteria(paper_flip())["altitude_lost_m"]}) == []


def test_a_flip_whose_climb_leaves_it_too_low_fails_the_altitude_criterion():
    """At 0.2 m g collective the rotation sinks; a weaker climb (1.4 m g instead of 1.8) starts it lower and
    slower, and the flip loses more than the criterion's 1 m below the height its rotation started from.
    From the climb's start (the old reading) it would have passed."""
    scn = with_climb(paper_flip(), WEAK_CLIMB_MG)
    result = run_offline(scn)
    m = result.metrics.as_dict()
    lim = criteria(paper_flip())
    assert judge(m, lim) == ["altitude_lost_m"], (m["altitude_lost_m"], lim)
    t, z = result.record[:, COL["t_s"]], result.record[:, COL["z"]]
    from_climb = altitude_lost_m(t, z, (scn.spec.maneuver.start_s, t[-1]))
    assert from_climb < lim["altitude_lost_m"] < m["altitude_lost_m"]
