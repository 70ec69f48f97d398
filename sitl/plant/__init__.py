"""The simulated vehicle, pure: what the controller flies, with no I/O, clocks or files.

Owns the rigid body with its rotors (``dynamics``, ``state``, ``rotors``:
paper eq 6), each rotor's motor and ESC (``motor``: the torque limit,
braking), the battery (``battery``) and the circuit of the two (``supply``:
sag, current), the seeded sensors (``sensors``) with the IMU chip between
truth and noise (``imu``: rotor vibration ``vibration``, the chip's
low-pass and decimation ``imu_filter``, range), the ESCs' rpm reports
(``esc_telemetry``), the external disturbance (``disturbance``), the sim
link's impairments and their fates in simulated time (``link_fates``), and
``SimPlant`` (``sim_plant``), the one plant both the offline loop and the
server fly.

Imports the standard library, ``autopilot.core``, itself and numpy only,
and numpy off the hot path (``sensors.Normals`` draws its noise in batches
of 4096 and hands out plain floats): no YAML, no sockets. Values come in as arguments
(plain floats, a ``Vehicle``, protocols such as ``disturbance.Disturbance``);
reading scenario files is sitl/eval/scenario.py's job.
"""
