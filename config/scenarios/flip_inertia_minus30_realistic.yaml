name: flip_inertia_minus30_realistic
description: >
  flip_inertia_minus30 (the paper's double flip with the controller's inertia
  model 30 % below the plant's) on the realistic vehicle, 25 ms rotor lag
  modelled by the ESO. No criteria.
duration_s: 3.0
seed: 1
vehicle: ../vehicle.yaml   # the realistic profile
motor_lag: true
model_inertia_scale: 0.7
start: {airborne: true, altitude_m: 10.0}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283,
           thrust_flip_mg: 0.4}  # FLIP_THR_FRAC's default (docs/method.md)
