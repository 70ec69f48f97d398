name: back_flip
description: >
  Double back-flip: negative rotation about body y (eq 14 with w_max
  26 rad/s, -2 turns from the integral), 25 ms motor lag modelled by the ESO.
duration_s: 3.0
seed: 1
vehicle: ../vehicle_ideal.yaml   # the paper's flip reversed, on the paper's vehicle
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: true
start: {airborne: true, altitude_m: 10.0}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: -2, rate_max_rad_s: 26.0}
