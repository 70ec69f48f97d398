name: campaign_double_flip
description: >
  Monte Carlo scenario (python -m sitl campaign): the paper's sec 4.2 double
  flip (eq 14 times, w_max 26 rad/s) started at 0.1 s, flown by the realistic
  vehicle (config/vehicle.yaml: motor torque limit, battery sag, vibration,
  IMU noise, filter and range, ESC telemetry) with a mild eq 12 torque
  disturbance, 0.3 N m peak (20 % of the N m stress reading). The run ends
  17 ms after T4 + 1 s, the end of the altitude-lost window. The campaign
  section randomises the plant only; the controller keeps the nominal model
  (25 ms rotor lag).
duration_s: 2.3
seed: 1
vehicle: ../vehicle.yaml   # the realistic profile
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
  thrust_flip_mg: 0.4   # FLIP_THR_FRAC's default: rotors kept spinning through the top (docs/method.md)
# Issue 13's tight criteria, on a realistic vehicle the controller only knows nominally. The airborne
# start's estimator begins at the true attitude (a vehicle found hovering aligned on the ground and flew
# since: sitl/eval/offline.py), so the initial tilt is no longer an error the settled limit must hold.
# Altitude lost is measured from the rotation's start (T1) to the lowest point until T4 + 1 s.
criteria:
  peak_rate_error_rad_s: 2.5    # ~10 % of w_max
  rms_rate_error_rad_s: 0.6
  attitude_error_deg_end: 1.5
  attitude_error_deg_settled: 1.0
  altitude_lost_m: 1.0
campaign:
  mass_scale: [0.9, 1.1]
  inertia_scale: [0.8, 1.2]            # per axis, plant only
  thrust_coef_scale: [0.95, 1.05]
  motor_time_constant_s: [0.015, 0.050]  # plant rotor lag; the controller keeps 25 ms
  disturbance_amplitude_scale: [0.0, 1.0]
  disturbance_phase_s: [0.0, 31.4159]  # one period of the eq 12 envelope sin(0.2 t)
  tilt_deg: 0.5                        # initial roll and pitch, each U(-0.5, 0.5) deg
  yaw_deg: 0.0
  noise_vehicle: null                  # the realistic profile's own noise, scaled below
  noise_scale: [0.5, 2.0]              # every white-noise and bias-walk level
  vibration_scale: [0.5, 2.0]          # hover VIBE ~5-19 m/s^2, inside ArduPilot's acceptable 30
  imbalance_spread: [0.1, 0.5]         # each rotor's imbalance drawn from the run's seed within 1 +- this
  battery_charge: [0.3, 1.0]           # from a full pack to one a pilot would land on
  esc_telemetry_probability: 0.5       # ESC telemetry on in half the runs
