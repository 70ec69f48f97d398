name: double_flip_no_lag
description: >
  Paper sec 4.2: airborne start, double flip about body y with eq 14 and the
  paper's own times (T = 0, 0.5, 0.7, 0.983, 1.183, 1.6 s; w_max 26 rad/s),
  motors respond instantly (no lag), no noise.
duration_s: 3.0
seed: 1
# the paper's sec 4.2 experiment, lag-free (tests/test_paper_experiments.py limits)
vehicle: ../vehicle_ideal.yaml
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: false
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
  peak_rate_error_rad_s: 0.3
  rms_rate_error_rad_s: 0.1
  attitude_error_deg_end: 0.5
  attitude_error_deg_settled: 0.1
  altitude_lost_m: 1.0
