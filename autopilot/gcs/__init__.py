"""``python -m autopilot.gcs``: a small asyncio ground station for the autopilot daemon (MAVLink 2 over UDP).

Layers, one concern each: ``connection`` (the UDP endpoint: send, wait for a
condition, STATUSTEXT capture), ``vehicle`` (commands, modes, parameters and
the vehicle's latest state), ``flip`` (the onboard and ground-streamed flip
flows) and ``cli`` (argparse, printing, exit codes). Failures are exceptions
from ``errors`` that carry their exit status.
"""
