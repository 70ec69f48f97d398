name: flip_inertia_plus30
description: >
  Double flip (paper sec 4.2 times), motors lag-free, with the controller's
  inertia model 30 % above the plant's: parametric uncertainty, the other way
  round from flip_inertia_minus30.
duration_s: 3.0
seed: 1
vehicle: ../vehicle_ideal.yaml   # the paper's parametric uncertainty on its vehicle
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: false
model_inertia_scale: 1.3
start: {airborne: true, altitude_m: 10.0}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283}
