"""The simulated vehicle, pure: what the controller flies, with no I/O, clocks or files.

Owns the rigid body with its rotors (``dynamics``, ``state``, ``rotors``:
paper eq 6), the seeded sensors (``sensors``) with the IMU chip between
truth and noise (``imu``: rotor vibration ``vibration``, the chip's
low-pass and decimation ``imu_filter``, range), the ESCs' rpm reports
(``esc_telemetry``), the external disturbance
(``disturbance``), the sim link's impairments and their fates in simulated
time (``link_fates``), and ``SimPlant`` (``sim_plant``), the one plant both
the offline loop and the server fly.

Imports the standard library, ``autopilot.core`` and itself only: no
numpy on the hot path, no YAML, no sockets. Values come in as arguments
(plain floats, a ``Vehicle``, protocols such as ``disturbance.Disturbance``);
reading scenario files is sitl/eval/scenario.py's job.
"""
