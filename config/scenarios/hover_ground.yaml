name: hover_ground
description: >
  Default scenario of `python -m sitl serve`: the vehicle rests level on the
  ground at the origin, rotors stopped, no disturbance, for up to an hour of
  simulated time; the controller (the daemon) arms and takes off.
duration_s: 3600.0
seed: 1
# The SITL's default, so the end-to-end tests and make demo fly the idealised vehicle until the next
# issue's controller holds up on config/vehicle.yaml (`serve --vehicle config/vehicle.yaml` flies that).
vehicle: ../vehicle_ideal.yaml
start: {airborne: false}
disturbance: {kind: none}
maneuver: {kind: hover}
