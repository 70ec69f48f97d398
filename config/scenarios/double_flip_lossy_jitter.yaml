name: double_flip_lossy_jitter
description: >
  The onboard double flip over the daemon's sim link with 10 % loss each way
  and 2 ms of jitter at 500 Hz, in simulated time (sitl/plant/link_fates.py
  SimTimeLink): a lost sample skips a control step, a lost answer holds the
  previous command, and most answers act one step late (some two), as
  `python -m sitl serve --no-lockstep --loss 0.1 --jitter-ms 2` does on the
  wall clock. delay_ms 0.4 each way stands in for the daemon's compute and
  loopback time there: it gives the command-age mix measured on the wall
  clock (about 14 % on time, 54 % one step late, 18 % two). 25 ms motor lag.
  The tilt and body rate after settling say whether the vehicle stays level
  and still after the flip.
duration_s: 5.0
seed: 1
vehicle: ../vehicle_ideal.yaml   # isolates the sim link's loss and jitter: nothing else imperfect
controller_config: ../controller_ideal.yaml   # the paper's ideal IMU: no gyro filter
motor_lag: true
link: {loss: 0.1, delay_ms: 0.4, jitter_ms: 2.0, seed: 1}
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
  hover_s: 0.417
  settle_s: 2.0          # tilt and |w| judged from T4 + 2 s to the end (the wall-clock sweep: 2-3 s after)
criteria:
  attitude_error_deg_settled: 5.0
