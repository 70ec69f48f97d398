name: hover_disturbance_nm
description: >
  Paper sec 4.1 with eq 12 read in N m: hover under 1.5 cos(50t) sin(5t)
  sin(0.2t) N m on body y for 10 s (230 rad/s^2 peak on the paper's vehicle,
  at the edge of its authority). No motor lag, no noise.
duration_s: 10.0
seed: 1
vehicle: ../vehicle_ideal.yaml   # the paper's sec 4.1 experiment read in N m
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: false
start: {airborne: true, altitude_m: 10.0}
disturbance: {kind: paper_eq12, axis: y, amplitude: 1.5, units: n_m}
maneuver: {kind: hover}
