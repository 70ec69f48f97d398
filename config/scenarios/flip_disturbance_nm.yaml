name: flip_disturbance_nm
description: >
  Double flip (paper sec 4.2 times) with motors lag-free, under eq 12 read in
  N m on body y (1.5 N m = 230 rad/s^2 peak, at the edge of authority): the
  stress case for disturbance rejection.
duration_s: 3.0
seed: 1
vehicle: ../vehicle_ideal.yaml   # the paper's robustness claim on its vehicle (ADRC/PID ratio in the tests)
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: false
start: {airborne: true, altitude_m: 10.0}
disturbance: {kind: paper_eq12, axis: y, amplitude: 1.5, units: n_m}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283}
