name: flip_inertia_minus30
description: >
  Double flip (paper sec 4.2 times), motors lag-free, with the controller's
  inertia model 30 % below the plant's: parametric uncertainty.
duration_s: 3.0
seed: 1
# the paper's parametric uncertainty on its vehicle (ADRC/PID ratio in the tests)
vehicle: ../vehicle_ideal.yaml
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: false
model_inertia_scale: 0.7
start: {airborne: true, altitude_m: 10.0}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283}
