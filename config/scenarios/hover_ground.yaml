name: hover_ground
description: >
  Default scenario of `python -m sitl serve`: the vehicle rests level on the
  ground at the origin, rotors stopped, no disturbance, for up to an hour of
  simulated time; the controller (the daemon) arms and takes off.
duration_s: 3600.0
seed: 1
start: {airborne: false}
disturbance: {kind: none}
maneuver: {kind: hover}
