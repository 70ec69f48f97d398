name: double_flip_lag_delay
description: >
  Paper sec 4.2: airborne start, double flip about body y with eq 14 and the
  paper's own times (T = 0, 0.5, 0.7, 0.983, 1.183, 1.6 s; w_max 26 rad/s),
  25 ms motor lag and one sample of command delay; the ESO models both.
duration_s: 3.0
seed: 1
# the paper's sec 4.2 experiment plus a delay (tests/test_paper_experiments.py limits)
vehicle: ../vehicle_ideal.yaml
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: true
delay_steps: 1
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
criteria:
  peak_rate_error_rad_s: 2.0
  rms_rate_error_rad_s: 0.5
  attitude_error_deg_end: 1.0
  attitude_error_deg_settled: 0.5
  altitude_lost_m: 1.0
