"""The plant as a MAVLink peer over UDP or TCP: ``python -m sitl serve`` (PX4's simulator API).

Owns the lifecycle (``serve``), the socket, UDP or a TCP listener read as
one frame per datagram (``plant_socket``), the two loops (``lockstep``,
``free_run``) and the protocols they see the server through
(``loop_host``), the sim-link messages (``hil_messages``: HIL_SENSOR,
HIL_STATE_QUATERNION, HEARTBEAT, ESC_STATUS), the wall-clock
impaired link (``lossy_link``), the options (``config``), the plant the
options ask for (``plant_setup``), the counters (``stats``) and the
ground-truth log (``truth_log``).

Imports plant, ``sitl.eval.scenario`` (to read the scenario it serves),
``sitl.paths``, ``autopilot.core``, ``autopilot.config``,
``autopilot.mavlink.codec``, ``autopilot.mavlink.framing`` and ``autopilot.realtime``; nothing in sitl
imports it but the command line.
"""
