# config/vehicle_ideal.yaml with a realistic MEMS IMU and barometer noise only (the levels
# config/vehicle.yaml has; sources there): one imperfection alone, as double_flip_noisy flies it.
mass_kg: 1.033
gravity_m_s2: 9.81
inertia_kg_m2: [0.00653, 0.00653, 0.010]
arm_length_m: 0.225
thrust_coef_n_s2: 8.0e-6
rotor_speed_max_rad_s: 1000.0
torque_coef_m: 0.016
rotor_inertia_kg_m2: 2.0e-5
motor_time_constant_s: 0.025
rotor_radius_m: 0.127
noise:
  gyro_noise_rad_s: 0.003
  gyro_bias_walk_rad_s2: 0.0005
  accel_noise_m_s2: 0.05
  accel_bias_walk_m_s3: 0.002
  baro_noise_m: 0.05
