name: triple_flip
description: >
  Three flips about body y: eq 14 with the paper's ramps and w_max 26 rad/s,
  the top hold from the integral (3 turns = 6 pi rad), 25 ms motor lag
  modelled by the ESO.
duration_s: 3.5
seed: 1
vehicle: ../vehicle_ideal.yaml   # the paper's flip with a third turn, on the paper's vehicle
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: true
start: {airborne: true, altitude_m: 10.0}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: 3, rate_max_rad_s: 26.0}
