name: campaign_double_flip
description: >
  Monte Carlo scenario (python -m sitl campaign): the paper's sec 4.2 double
  flip (eq 14 times, w_max 26 rad/s) started at 0.1 s, flown by a noisy
  (vehicle_noisy.yaml), lagged plant with a mild eq 12 torque disturbance,
  0.3 N m peak (20 % of the N m stress reading). The run ends 17 ms after the
  settled-error sample (T4 + 0.9 s). The campaign section randomises the
  plant only; the controller keeps the nominal model (25 ms rotor lag).
duration_s: 2.2
seed: 1
vehicle: ../vehicle_noisy.yaml
motor_lag: true
eso_motor_model: true
# One RK4 step per 2 ms control period (the rotor lag is solved exactly, and
# at 26 rad/s w dt = 0.05 rad): the committed flips' metrics change by < 0.1 %
# against 4 sub-steps, and over 400 seeded runs the campaign's p50/p90/p99
# agree with 1 and 2 sub-steps within sampling noise, at 13 % less cost.
physics_substeps: 1
start: {airborne: true, altitude_m: 10.0}
disturbance: {kind: paper_eq12, axis: y, amplitude: 0.3, units: n_m}
maneuver:
  kind: flip
  start_s: 0.1
  axis: pitch
  turns: 2
  rate_max_rad_s: 26.0
  ramp_up_s: 0.2
  ramp_down_s: 0.2
  elevation_s: 0.5
  top_s: 0.283          # the paper's T3 - T2: integrates to 12.558 rad
  hover_s: 0.417
  settle_s: 0.9
# A noisy, lagged flip on a vehicle the controller only knows nominally:
# looser than the noise-free lag scenario (2.0 / 0.5 / 1.0 / 0.5 / 1.0). An
# airborne start tilted by a degree is invisible to the accelerometer (it
# reads thrust only), so the initial tilt stays in the attitude error one for
# one: the settled limit leaves room for it.
criteria:
  peak_rate_error_rad_s: 3.0    # 12 % of w_max
  rms_rate_error_rad_s: 0.8
  attitude_error_deg_end: 5.0
  attitude_error_deg_settled: 3.0
  altitude_lost_m: 1.0
campaign:
  mass_scale: [0.9, 1.1]
  inertia_scale: [0.8, 1.2]            # per axis, plant only
  thrust_coef_scale: [0.95, 1.05]
  motor_time_constant_s: [0.015, 0.035]
  disturbance_amplitude_scale: [0.0, 1.0]
  disturbance_phase_s: [0.0, 31.4159]  # one period of the eq 12 envelope sin(0.2 t)
  tilt_deg: 1.0                        # initial roll and pitch, each U(-1, 1) deg
  yaw_deg: 0.0
  noise_vehicle: ../vehicle_noisy.yaml
