name: flip_disturbance_nm_realistic
description: >
  flip_disturbance_nm (the paper's double flip under eq 12 read in N m on
  body y, 1.5 N m peak) on the realistic vehicle: its rotors lag 25 ms (the
  ESO models it) and their spin-up is limited by the motors' torque, so the
  disturbance meets the authority a 2212-class motor really has. No criteria.
duration_s: 3.0
seed: 1
vehicle: ../vehicle.yaml   # the realistic profile
motor_lag: true
start: {airborne: true, altitude_m: 10.0}
disturbance: {kind: paper_eq12, axis: y, amplitude: 1.5, units: n_m}
maneuver: {kind: flip, start_s: 0.5, axis: pitch, turns: 2, rate_max_rad_s: 26.0, top_s: 0.283,
           thrust_flip_mg: 0.4}  # FLIP_THR_FRAC's default (docs/method.md)
