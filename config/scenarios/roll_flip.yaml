name: roll_flip
description: >
  The paper's double flip about body x instead of y (eq 14, w_max 26 rad/s,
  two turns from the integral), 25 ms motor lag modelled by the ESO.
duration_s: 3.0
seed: 1
vehicle: ../vehicle_ideal.yaml   # the paper's flip about the other axis, on the paper's vehicle
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: true
start: {airborne: true, altitude_m: 10.0}
maneuver: {kind: flip, start_s: 0.5, axis: roll, turns: 2, rate_max_rad_s: 26.0}
