name: paper_double_flip_realistic
description: >
  The paper's sec 4.2 double flip (eq 14, the paper's times, w_max 26 rad/s)
  on the realistic vehicle (config/vehicle.yaml: motor torque limit, braking
  ESC, battery sag, vibration, IMU noise, filter, aliasing and range, ESC
  telemetry), flown by the shipped defaults, which are tuned on it; the
  controller is told the nominal 25 ms rotor lag. tests/test_realistic_flight.py
  holds it to peak 2.5 rad/s, RMS 0.5 (0.35 with ESC telemetry), end 1.5 deg,
  settled 1 deg and altitude lost 1 m on seeds 1-3.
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
  thrust_flip_mg: 0.4   # FLIP_THR_FRAC's default: rotors kept spinning through the top (docs/method.md)
