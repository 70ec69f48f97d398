# PX4's SIH quad-X (airframe 10040_sihsim_quadx) as RotorPy 3.0.0 models it
# (rotorpy/vehicles/px4_sihsim_quadx_params.py, "aligned with PX4 SIH parameters"): the vehicle file the
# daemon flies RotorPy's PX4 bridge with (tests/test_rotorpy_flight.py). Units are in the key names'
# schema (autopilot/core/vehicle.py); sources per line. The thrust model matches RotorPy's: a command u
# asks for rotor speed u x rotor_speed_max (RotorPy: controls[i] * rotor_speed_max), thrust k_eta w^2,
# so 4 x 5 N = 20 N at full speed and the hover command is sqrt(9.81 / 20) = 0.70 (MPC_THR_HOVER 0.49
# of full thrust, which vehicle_defaults derives from this file). No motor, battery or esc_telemetry
# section: RotorPy has no motor current limit, no battery and sends no ESC_STATUS.
mass_kg: 1.0                   # SIH_MASS; RotorPy mass
gravity_m_s2: 9.81             # RotorPy's Imu gravity_vector and Multirotor weight
inertia_kg_m2: [0.025, 0.025, 0.030]  # SIH_IXX, SIH_IYY, SIH_IZZ; RotorPy Ixx, Iyy, Izz
# RotorPy rotor_pos r_i = d (+-1, +-1, 0) with d = 0.17 m (SIH_L_ROLL/SIH_L_PITCH style offsets): the
# centre-to-rotor distance is d sqrt(2). r1 front-right, r2 back-left, r3 front-left, r4 back-right is
# PX4's quad-X order, and rotor_directions -1, -1, 1, 1 (yaw moment about FLU z) are rotors 1 and 2 CCW
# seen from above, 3 and 4 CW: our rotor_yaw_signs.
arm_length_m: 0.2404           # d sqrt(2); the rotor list below places the rotors exactly
# By output index, body FRD (RotorPy's FLU y flips sign): PX4's CA_ROTORn_PX/PY and KM's sign for SIH's quad-X.
rotors:
  - {position_m: [ 0.17,  0.17, 0.0], direction: ccw}   # 1 front right (RotorPy r1)
  - {position_m: [-0.17, -0.17, 0.0], direction: ccw}   # 2 back left (r2)
  - {position_m: [ 0.17, -0.17, 0.0], direction: cw}    # 3 front left (r3)
  - {position_m: [-0.17,  0.17, 0.0], direction: cw}    # 4 back right (r4)
thrust_coef_n_s2: 5.0e-6       # RotorPy k_eta = SIH_T_MAX / rotor_speed_max^2 (5 N per rotor)
rotor_speed_max_rad_s: 1000.0  # RotorPy rotor_speed_max ("full throttle"); rotor_speed_min 0
torque_coef_m: 0.02            # RotorPy k_m / k_eta = 1e-7 / 5e-6 (SIH_Q_MAX / SIH_T_MAX)
# RotorPy integrates no rotor inertia (no spin-up reaction torque about yaw): the schema's least value.
rotor_inertia_kg_m2: 0.0
motor_time_constant_s: 0.05    # SIH_T_TAU; RotorPy tau_m
drag_coef_n_s2_m2: 0.01        # RotorPy c_Dx = c_Dy = c_Dz (parasitic drag, N/(m/s)^2)
ground_effect: false           # RotorPy's k_z, k_h, k_flap are 0: no induced-inflow or ground effect
rotor_radius_m: 0.127          # unused without ground effect; the schema's 10" default
noise:
  # RotorPy's Imu() defaults (PX4Multirotor builds it so): std = noise_density x sqrt(sampling_rate 500 / 2);
  # no bias walk (random_walk 0).
  gyro_noise_rad_s: 0.0016     # 1e-4 x sqrt(250)
  gyro_bias_walk_rad_s2: 0.0
  accel_noise_m_s2: 0.023      # 0.038^2 x sqrt(250)
  accel_bias_walk_m_s3: 0.0
  baro_noise_m: 0.0            # the bridge has no barometer (HIL_SENSOR flags accel and gyro only)
