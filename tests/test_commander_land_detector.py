"""Land detection in PX4's three stages from thrust, the accelerometer and the rates, never the estimated
vertical speed (autopilot/commander/land_detector.py)."""

from __future__ import annotations

from autopilot.commander.land_detector import TRIGGER_S, LandDetector, Landing
from autopilot.identity.px4_modes import FlightMode

G = 9.81
W = 9.81  # weight, N (1 kg)
MIN_N = 0.1 * W
DT = 0.004
ON_GROUND = (0.0, 0.0, -G)  # the ground carries what the thrust does not: |f| = g
STILL = (0.0, 0.0, 0.0)


def run(det: LandDetector, seconds: float, *, landed: bool, thrust_n: float, accel=ON_GROUND, gyro=STILL,
        mode: FlightMode = FlightMode.LAND, descending: bool = True, armed: bool = True) -> list[Landing]:
    out = []
    for _ in range(round(seconds / DT)):
        change = det.update(landed, armed, mode, descending, thrust_n, W, MIN_N, accel, gyro, G, DT)
        out.append(change)
        if change is Landing.TOUCHDOWN:
            landed = True
        elif change is Landing.LIFTOFF:
            landed = False
    return out


def in_the_air() -> LandDetector:
    det = LandDetector()
    det.reset(False)
    return det


def test_resting_on_low_thrust_lands_after_the_three_stages():
    det = in_the_air()
    changes = run(det, 3 * TRIGGER_S + 0.1, landed=False, thrust_n=0.1 * W)
    k = changes.index(Landing.TOUCHDOWN)
    assert 3 * TRIGGER_S - 2 * DT <= k * DT <= 3 * TRIGGER_S + 2 * DT


def test_falling_on_idle_rotors_never_lands_whatever_the_vertical_speed_says():
    det = in_the_air()
    # Free fall (|f| ~ 0) and a vehicle sinking on 30 % thrust (|f| = 0.3 g): no ground under either.
    assert Landing.TOUCHDOWN not in run(det, 10.0, landed=False, thrust_n=0.0, accel=STILL)
    assert Landing.TOUCHDOWN not in run(det, 10.0, landed=False, thrust_n=0.3 * W, accel=(0.0, 0.0, -0.3 * G))


def test_hovering_never_lands():
    det = in_the_air()
    assert Landing.TOUCHDOWN not in run(det, 10.0, landed=False, thrust_n=W, mode=FlightMode.LOITER,
                                        descending=False)


def test_a_climb_rate_mode_must_be_asked_to_descend_before_ground_contact():
    det = in_the_air()
    assert Landing.TOUCHDOWN not in run(det, 5.0, landed=False, thrust_n=0.1 * W, mode=FlightMode.LOITER,
                                        descending=False)
    assert Landing.TOUCHDOWN in run(det, 5.0, landed=False, thrust_n=0.1 * W, mode=FlightMode.STABILIZED,
                                    descending=False)


def test_rotating_on_the_ground_is_not_landed():
    det = in_the_air()
    assert Landing.TOUCHDOWN not in run(det, 5.0, landed=False, thrust_n=0.1 * W, gyro=(0.6, 0.0, 0.0))


def test_landed_is_left_in_the_step_the_thrust_rises():
    det = LandDetector()
    det.reset(True)  # armed from the ground
    assert run(det, 1.0, landed=True, thrust_n=0.05 * W, mode=FlightMode.LOITER, descending=False) == \
        [Landing.NO_CHANGE] * round(1.0 / DT)
    changes = run(det, DT, landed=True, thrust_n=0.6 * W, mode=FlightMode.TAKEOFF, descending=False)
    assert changes == [Landing.LIFTOFF]


def test_disarmed_counts_as_landed_only_once_it_rests():
    det = LandDetector()
    assert Landing.AT_REST not in run(det, 2.0, landed=False, thrust_n=0.0, accel=STILL, armed=False)
    assert Landing.AT_REST in run(det, 0.3, landed=False, thrust_n=0.0, armed=False)  # the accel low-pass settles
