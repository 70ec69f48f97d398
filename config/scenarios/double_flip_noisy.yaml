name: double_flip_noisy
description: >
  The paper's double flip (sec 4.2 times, 25 ms motor lag modelled by the
  ESO) with the realistic IMU and barometer noise of vehicle_noisy.yaml
  (gyro 0.003 rad/s per sample plus bias walk).
duration_s: 3.0
seed: 1
vehicle: ../vehicle_noisy.yaml   # the idealised vehicle plus IMU noise: one imperfection alone
motor_lag: true
start: {airborne: true, altitude_m: 10.0}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283}
