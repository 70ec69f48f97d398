name: paper_double_flip_realistic_no_lag_model
description: >
  paper_double_flip_realistic with the controller told of no rotor lag at
  all (eso_motor_model false: its motor model has no lag and no delay). The
  plant's rotors still lag 25 ms and are limited by the motors' torque; with
  ESC telemetry the model follows the reported rotors and fits their lag,
  without it the flight core estimates the lag from the torque and the rate
  (autopilot/core/lag_estimator.py). The PID baseline needs no lag model.
duration_s: 3.0
seed: 1
vehicle: ../vehicle.yaml   # the realistic profile
motor_lag: true
eso_motor_model: false
start: {airborne: true, altitude_m: 10.0}
maneuver:
  kind: flip
  start_s: 0.5
  axis: pitch
  turns: 2
  rate_max_rad_s: 26.0
  ramp_up_s: 0.2
  ramp_down_s: 0.2
  elevation_s: 0.5
  top_s: 0.283          # the paper's T3 - T2 (T3 = 0.983 s): integrates to 12.558 rad
  hover_s: 0.417
  thrust_flip_mg: 0.4   # FLIP_THR_FRAC's default: rotors kept spinning through the top (docs/method.md)
