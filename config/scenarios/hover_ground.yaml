name: hover_ground
description: >
  Default scenario of `python -m sitl serve`: the vehicle rests level on the
  ground at the origin, rotors stopped, no disturbance, for up to an hour of
  simulated time; the controller (the daemon) arms and takes off.
duration_s: 3600.0
seed: 1
# The SITL's default, so the end-to-end tests and make demo fly the realistic vehicle (motor torque limit,
# battery sag, vibration, IMU noise and filter, ESC telemetry); `serve --vehicle config/vehicle_ideal.yaml`
# flies the paper's idealised one.
vehicle: ../vehicle.yaml
start: {airborne: false}
disturbance: {kind: none}
maneuver: {kind: hover}
