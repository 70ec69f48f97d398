name: paper_double_flip_realistic
description: >
  The paper's sec 4.2 double flip (eq 14, the paper's times, w_max 26 rad/s)
  on the realistic vehicle (config/vehicle.yaml: motor torque limit, braking
  ESC, battery sag, vibration, IMU noise, filter, aliasing and range, ESC
  telemetry), flown by today's controller and defaults, which model the
  25 ms rotor lag and nothing else. No criteria: the evaluation shows what it
  does, the next issue makes it hold up.
duration_s: 3.0
seed: 1
vehicle: ../vehicle.yaml   # the realistic profile (every scenario's default, named for the reader)
motor_lag: true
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
