"""Evaluation in-process: the offline loop, scenarios, metrics, the matrix, reports, figures, campaigns.

Owns the scenario files' schema and loading (``scenario``), the offline
closed loop (``offline``: plant + flight core, no networking), the flight
record (``record``), the metrics (``metrics``), the evaluation matrix
(``matrix``, flown by ``evaluate`` into ``report`` and ``figures``) and its
sweeps of one plant field (``sweep``), the
reading of a served flight back (``flight_report``) and the Monte Carlo
campaigns (``campaign``).

Imports plant, ``autopilot.core``, ``autopilot.params``,
``autopilot.config`` and ``sitl.paths``; never ``sitl.server`` (the link
model it shares with the server is ``sitl.plant.link_fates``). matplotlib
and ray are optional and imported only where a figure is drawn or Ray is
asked for.
"""
