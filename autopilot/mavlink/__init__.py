"""The wire: PX4 identity and modes, the bare struct codec of the hot sim-link messages (MAVLink 1 and 2,
signed or not), the UDP link with its tlog, the sim link's TCP client and the stream reframer it uses,
MAVLink 2 signing, telemetry (with the plant's vibration, ESC and battery reports), the command handler and
the parameter protocol.

Contract: imports ``autopilot.core``, ``autopilot.commander`` and ``autopilot.params``; never
``autopilot.daemon``. Every message from outside is validated here before it becomes a commander call.
"""
