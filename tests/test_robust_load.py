"""Ten ground stations at once: the vehicle keeps hovering, no control step is missed, every client is served.

Behaviour only (timing is ``make bench``'s, benchmarks/bench_load.py): ten
clients, half on the GCS link and half on the API link, each with heartbeats,
a 50 Hz setpoint stream, parameter-list and message-interval requests, for a
few seconds of real-time lockstep hover.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks import bench_load

CLIENTS = 10
HOVER_S = 3.0


def test_ten_ground_stations_are_all_served_while_the_vehicle_hovers_and_no_step_is_missed(tmp_path: Path) -> None:
    r = bench_load.flight(tmp_path, CLIENTS, HOVER_S)
    assert len(r.clients) == CLIENTS
    for i, c in enumerate(r.clients):
        assert c.heartbeats >= HOVER_S - 1, (i, c.heartbeats)
        assert c.param_list_complete, (i, len(c.params), c.param_count)
        assert c.acks >= 2, (i, c.acks)  # both message-interval requests answered
    assert r.sitl["steps"] > 0 and r.steps_missed == 0, (r.sitl["steps"], r.daemon["steps"])
    assert r.altitude_end_m == pytest.approx(3.0, abs=0.3)
