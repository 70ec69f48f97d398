# The evaluation matrix of `python -m sitl evaluate` (sitl/eval/matrix.py has the schema, sitl/eval/sweep.py
# the sweeps'). The paper's scenarios fly config/vehicle_ideal.yaml, the realistic rows config/vehicle.yaml.
# Paths are relative to this file. Every scenario is flown by every controller.
reference: pid            # the ratio columns divide the first controller by these
controllers:
  - {name: adrc, kind: adrc, label: "ADRC"}
  - {name: pid, kind: pid, label: "PID baseline (P 60 1/s, I 100 1/s^2)"}
  - name: pid_hot
    kind: pid
    label: "PID high gain (roll/pitch P 160 1/s, I 200 1/s^2)"
    pid_p_1_s: [160.0, 160.0, 30.0]     # yaw as the baseline
    pid_i_1_s2: [200.0, 200.0, 50.0]
scenarios:
  - {file: scenarios/paper_double_flip.yaml, label: "nominal double flip (25 ms lag, modelled)"}
  - {file: scenarios/double_flip_no_lag.yaml, label: "nominal double flip, lag-free"}
  - {file: scenarios/double_flip_lag_delay.yaml, label: "motor lag + one-sample delay"}
  - {file: scenarios/flip_inertia_minus30.yaml, label: "inertia model -30 % (lag-free)"}
  - {file: scenarios/flip_inertia_plus30.yaml, label: "inertia model +30 % (lag-free)"}
  - {file: scenarios/flip_disturbance_nm.yaml, label: "flip under the N m disturbance (lag-free)"}
  - {file: scenarios/paper_disturbance.yaml, label: "hover, sec 4.1 disturbance in rad/s^2"}
  - {file: scenarios/hover_disturbance_nm.yaml, label: "hover, sec 4.1 disturbance in N m"}
  - {file: scenarios/double_flip_noisy.yaml, label: "double flip, gyro/accel/baro noise"}
  - {file: scenarios/triple_flip.yaml, label: "triple flip"}
  - {file: scenarios/roll_flip.yaml, label: "roll double flip"}
  - {file: scenarios/back_flip.yaml, label: "back-flip (negative pitch)"}
  # The realistic profile (config/vehicle.yaml, ESC telemetry on), flown by the shipped defaults.
  - {file: scenarios/paper_double_flip_realistic.yaml, label: "realistic vehicle: nominal double flip"}
  - {file: scenarios/paper_double_flip_realistic_no_lag_model.yaml, label: "realistic vehicle: controller told of no lag"}
  - {file: scenarios/flip_disturbance_nm_realistic.yaml, label: "realistic vehicle: flip under the N m disturbance"}
  - {file: scenarios/flip_inertia_minus30_realistic.yaml, label: "realistic vehicle: inertia model -30 %"}
figures:
  disturbance: scenarios/paper_disturbance.yaml   # Fig 2: zeta vs zeta^ and ISE(t), sec 4.1
  flip: scenarios/paper_double_flip.yaml          # Figs 3 and 4
acceptance:   # the issue's targets on the RMS rate error, ADRC / PID baseline
  - {scenario: flip_disturbance_nm, max_ratio: 0.35}
  - {scenario: flip_inertia_minus30, max_ratio: 0.25}
sweeps:   # one field of the plant's vehicle stepped through values; the controllers keep their model
  - name: gyro_noise
    label: gyro white noise per sample
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: noise.gyro_noise_rad_s
    unit: rad/s
    seeds: [1, 2, 3]
    values: [0.0, 0.003, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1]   # 0.003: the realistic profile's
  - name: gyro_noise_no_esc
    label: gyro white noise per sample, without ESC telemetry
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: noise.gyro_noise_rad_s
    unit: rad/s
    seeds: [1, 2, 3]
    values: [0.0, 0.003, 0.02, 0.05, 0.1]
    fixed: [{label: no ESC telemetry, field: esc_telemetry.enabled, value: 0.0}]
  # The observer's bandwidth against noise: RMS against w_o at three gyro noise levels (the PID has no
  # observer: its line is flat, its level the noise's cost to it).
  - name: eso_bw_noise_0003
    label: "observer bandwidth w_o, gyro noise 0.003 rad/s (the profile's)"
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: controller.adrc.eso_bandwidth_rad_s
    unit: rad/s
    seeds: [1, 2, 3]
    values: [150.0, 250.0, 400.0, 600.0, 800.0]   # 400: the shipped ADRC_ESO_BW
  - name: eso_bw_noise_002
    label: "observer bandwidth w_o, gyro noise 0.02 rad/s"
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: controller.adrc.eso_bandwidth_rad_s
    unit: rad/s
    seeds: [1, 2, 3]
    values: [150.0, 250.0, 400.0, 600.0, 800.0]
    fixed: [{label: gyro noise 0.02, field: noise.gyro_noise_rad_s, value: 0.02}]
  - name: eso_bw_noise_005
    label: "observer bandwidth w_o, gyro noise 0.05 rad/s"
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: controller.adrc.eso_bandwidth_rad_s
    unit: rad/s
    seeds: [1, 2, 3]
    values: [150.0, 250.0, 400.0, 600.0, 800.0]
    fixed: [{label: gyro noise 0.05, field: noise.gyro_noise_rad_s, value: 0.05}]
  # A plant lag the controller does not know (it keeps 25 ms), with and without ESC telemetry.
  - name: plant_lag
    label: plant rotor lag (the controller keeps 25 ms), with ESC telemetry
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: motor_time_constant_s
    unit: s
    seeds: [1, 2, 3]
    values: [0.015, 0.025, 0.035, 0.05]
  - name: plant_lag_no_esc
    label: plant rotor lag (the controller keeps 25 ms), without ESC telemetry
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: motor_time_constant_s
    unit: s
    seeds: [1, 2, 3]
    values: [0.015, 0.025, 0.035, 0.05]
    fixed: [{label: no ESC telemetry, field: esc_telemetry.enabled, value: 0.0}]
  - name: motor_current
    label: motor current limit (torque Kt (I - I0), Kt = 0.0104 N m/A)
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: motor.current_max_a
    unit: A
    seeds: [1, 2, 3]
    values: [5.0, 10.0, 15.0, 20.0, 30.0, 40.0]   # 20 A: the realistic profile's (0.20 N m)
    extra:
      # 200 A (the bound), Kt x 199.5 A = 2.07 N m: the torque never limits (the pack still sags)
      - {label: 200 A (no torque limit), field: motor.current_max_a, value: 200.0}
  # Which imperfection costs what: the accelerometer's vibration stepped, and single effects off.
  - name: vibration
    label: accelerometer vibration per rotor at hover
    scenario: scenarios/paper_double_flip_realistic.yaml
    field: imu.vibration_accel_m_s2
    unit: m/s^2
    seeds: [1, 2, 3]
    values: [0.0, 3.0, 6.0, 12.0, 19.0]   # 6: the realistic profile's (hover VIBE ~10 m/s^2); 19: +-30 m/s^2
    extra:
      - {label: no gyro vibration, field: imu.vibration_gyro_rad_s, value: 0.0}
      - {label: ideal supply (no pack), field: battery.cells, value: 0.0}
      - {label: ESC without braking, field: motor.esc_brake, value: 0.0}
