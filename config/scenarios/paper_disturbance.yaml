name: paper_disturbance
description: >
  Paper sec 4.1: hover with the eq 12 disturbance on body y for 10 s, read in
  rad/s^2 (eq 6 has no J on the left: torque = 1.5 J_yy cos 50t sin 5t sin 0.2t).
  No motor lag, no noise; the ESO's ISE (eq 13) is the metric.
duration_s: 10.0
seed: 1
vehicle: ../vehicle_ideal.yaml   # the paper's sec 4.1 experiment (ISE limit in the tests)
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: false
start: {airborne: true, altitude_m: 10.0}
disturbance: {kind: paper_eq12, axis: y, amplitude: 1.5, units: rad_s2}
maneuver: {kind: hover}
