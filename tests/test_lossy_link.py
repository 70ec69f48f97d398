"""The lossy sim link's pieces, without a flight: the wall-clock link (sitl/server/lossy_link.py LossyLink), the
simulated-time one (SimTimeLink), the daemon's IMU watch (autopilot/daemon/imu_watch.py), and the refused flags.

Flights over the link are tests/test_robust_lossy.py.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from autopilot.daemon.imu_watch import ImuWatch, Verdict
from sitl.plant.link_fates import Impairment, SimTimeLink
from sitl.server.lossy_link import LossyLink

import harness

STEP_S = 0.002
STEP_US = 2000


def pushed_through(imp: Impairment, n: int, period_s: float = STEP_S) -> list[tuple[float, int]]:
    link: LossyLink[int] = LossyLink(imp, 0, 1.5 * period_s)
    out = []
    for i in range(n):
        now = i * period_s
        link.push(i, now)
        out += [(now, x) for x in link.due(now)]
    out += [(1e9, x) for x in link.due(1e9)]
    return out


def test_the_same_seed_loses_the_same_datagrams_and_another_seed_others() -> None:
    a = [x for _, x in pushed_through(Impairment(loss=0.1, seed=3), 2000)]
    b = [x for _, x in pushed_through(Impairment(loss=0.1, seed=3), 2000)]
    c = [x for _, x in pushed_through(Impairment(loss=0.1, seed=4), 2000)]
    assert a == b and a != c
    assert 0.08 < 1 - len(a) / 2000 < 0.12


def test_jitter_delays_within_its_bound_and_keeps_the_order() -> None:
    out = pushed_through(Impairment(jitter_ms=2.0, seed=1), 1000, period_s=0.0005)
    assert [x for _, x in out] == list(range(1000))


def test_reordering_lets_the_next_datagram_overtake_and_duplication_delivers_twice() -> None:
    out = [x for _, x in pushed_through(Impairment(reorder=0.05, dup=0.05, seed=2), 2000)]
    inversions = sum(1 for p, q in zip(out, out[1:], strict=False) if q < p)
    repeats = len(out) - len(set(out))
    assert sorted(set(out)) == list(range(2000))
    assert 50 < inversions < 150 and 50 < repeats < 150


def test_a_stall_holds_back_samples_for_its_length_of_simulated_time() -> None:
    imp = Impairment(stall_at_s=1.0, stall_ms=100.0)
    stalled = [k for k in range(1000) if imp.stalled(k * STEP_S)]
    assert stalled == list(range(500, 550))


def test_a_stall_after_arming_waits_for_the_arming_time_then_holds_back_samples_from_it() -> None:
    """--stall-after-arming: the flight from arming on is the same whenever the ground station arms, so a stall
    counted from arming falls in the same phase of it every run."""
    imp = Impairment(stall_at_s=1.0, stall_ms=100.0, stall_from_arming=True)
    assert imp.active and not any(imp.stalled(k * STEP_S) for k in range(5000))  # not anchored: never
    armed = imp.anchored(2.5)
    assert [k for k in range(5000) if armed.stalled(k * STEP_S)] == list(range(1750, 1800))
    assert armed.anchored(4.0) == armed  # anchored once


@pytest.mark.parametrize("flags", [["--stall-after-arming"], ["--stall-after-arming", "--stall-at", "1",
                                                               "--no-lockstep"]])
def test_a_stall_after_arming_without_stall_at_or_on_the_wall_clock_is_refused_with_exit_2(flags: list[str]) -> None:
    r = subprocess.run([sys.executable, "-m", "sitl", "serve", *flags], cwd=harness.REPO, env=harness.env(),
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "--stall-after-arming needs --stall-at" in r.stderr, r.stderr


@pytest.mark.parametrize("flag", ["--dup", "--reorder"])
def test_duplication_and_reordering_without_no_lockstep_are_refused_with_exit_2(flag: str) -> None:
    r = subprocess.run([sys.executable, "-m", "sitl", "serve", flag, "0.1"], cwd=harness.REPO, env=harness.env(),
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "--no-lockstep" in r.stderr, r.stderr


# --- the link in simulated time (lockstep SITL, offline loop) ---------------------------------------------------

def through_sim_link(imp: Impairment, n: int) -> tuple[SimTimeLink, list[int | None]]:
    """Feed n steps; the controller answers each sample it gets with the sample's index. Per step: which
    sample's answer acted (None before the first one)."""
    link = SimTimeLink(imp, STEP_S)
    acted: list[int | None] = []
    held: int | None = None
    for k in range(n):
        if link.sample_reaches_controller(k):
            link.answer(k)
        held = link.acting(k, held)  # type: ignore[assignment]
        acted.append(held)
    return link, acted


def test_an_unimpaired_sim_link_applies_every_answer_over_its_own_step() -> None:
    link, acted = through_sim_link(Impairment(seed=1), 100)
    assert acted == list(range(100))
    assert link.counts.ages == {0: 100} and link.counts.late_fraction() == 0.0


def test_a_delay_over_one_period_makes_every_answer_act_a_whole_step_late() -> None:
    link, acted = through_sim_link(Impairment(delay_ms=0.6, seed=1), 100)  # 1.2 ms round trip: in time
    assert acted == list(range(100))
    link, acted = through_sim_link(Impairment(delay_ms=1.5, seed=1), 100)  # 3 ms: one step late
    assert acted == [None, *range(99)] and link.counts.ages == {1: 99}


def test_sim_link_loss_and_jitter_are_seeded_and_a_newer_answer_overtakes_an_older_one() -> None:
    imp = Impairment(loss=0.1, jitter_ms=2.0, delay_ms=0.4, seed=1)
    a, acted = through_sim_link(imp, 5000)
    _, again = through_sim_link(imp, 5000)
    _, other = through_sim_link(Impairment(loss=0.1, jitter_ms=2.0, delay_ms=0.4, seed=2), 5000)
    assert acted == again and acted != other
    assert 0.08 < a.counts.samples_lost / 5000 < 0.12 and 0.08 < a.counts.answers_lost / 4500 < 0.12
    assert {0, 1, 2} <= a.counts.ages.keys() and 0.75 < a.counts.late_fraction() < 0.95
    got = [x for x in acted if x is not None]
    assert got == sorted(got)  # order kept: the plant never goes back to an older answer
    assert len(set(got)) < 0.9 * 4500 * 0.9  # many answers were overtaken before they could act


def test_a_stall_holds_back_samples_in_simulated_time_too() -> None:
    link, acted = through_sim_link(Impairment(stall_at_s=1.0, stall_ms=100.0), 1000)
    assert link.counts.samples == 950 and acted[549] == 499  # steps 500..549 sent nothing: the plant held


def test_the_imu_watch_drops_reordered_samples_answers_resends_and_reports_losses() -> None:
    w = ImuWatch(STEP_S, report_period_s=1.0)
    window = 0.05
    assert w.classify(0, 0.0, window) is Verdict.NEW
    assert w.classify(STEP_US, 0.002, window) is Verdict.NEW
    assert w.classify(STEP_US, 0.003, window) is Verdict.RESENT
    assert w.classify(4 * STEP_US, 0.008, window) is Verdict.NEW  # two samples lost
    assert w.classify(3 * STEP_US, 0.009, window) is Verdict.STALE  # overtaken on the way
    assert w.classify(5 * STEP_US, 0.025, window) is Verdict.NEW  # 15 ms late
    assert w.report(0.5) is None
    text = w.report(1.0)
    assert text == "IMU: 2 lost 1 reordered gap 6ms late 15ms", text
    assert w.report(2.5) is None  # a quiet period says nothing
    assert w.classify(10**6, 2.6, window) is Verdict.NEW
    assert w.classify(10**6 - 60_000, 2.61, window) is Verdict.STALE  # one stray old sample: dropped
    assert w.classify(10**6 + STEP_US, 2.62, window) is Verdict.NEW
    assert w.classify(0, 2.7, window) is Verdict.STALE  # a restarted plant's first sample: not yet believed
    assert w.classify(0, 2.8, window) is Verdict.NEW  # its resend confirms the new time base
