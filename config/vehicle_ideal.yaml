# The idealised vehicle: the paper's quadrotor (sec 4) plus stated choices for what the paper leaves
# out, with none of a real vehicle's imperfections. The paper-reproduction scenarios fly it (and, until
# the next issue's controller holds up on config/vehicle.yaml, the SITL's default scenario, so the
# end-to-end tests and `make demo` too). Units are in the key names' schema (autopilot/core/vehicle.py);
# sources per line. No motor, battery, imu or esc_telemetry section: each takes its default, which is the
# effect off (autopilot/params/defs.py): rotors as hard as commanded, an ideal supply, a perfect IMU.
mass_kg: 1.033                 # paper sec 4
gravity_m_s2: 9.81             # paper sec 4
# Jxx = Jyy = 0.00653 from the paper; Jzz unstated: 0.010 is typical for a
# 450 mm X frame (yaw inertia ~1.5x roll/pitch).
inertia_kg_m2: [0.00653, 0.00653, 0.010]
arm_length_m: 0.225            # choice: 450 mm class X frame
# Choice: ~8 N per rotor at 1000 rad/s (a 10" prop on a 900 kV motor at 4S),
# 31 N total = 3.2:1 thrust-to-weight, enough authority for flips.
thrust_coef_n_s2: 8.0e-6
rotor_speed_max_rad_s: 1000.0
torque_coef_m: 0.016           # choice: k_m/k_f typical of 10" props
rotor_inertia_kg_m2: 2.0e-5    # choice: rotor + bell of a 2212 motor
motor_time_constant_s: 0.025   # choice per paper-notes (~25 ms)
drag_coef_n_s2_m2: 0.0
ground_effect: false
rotor_radius_m: 0.127
noise:
  gyro_noise_rad_s: 0.0
  gyro_bias_walk_rad_s2: 0.0
  accel_noise_m_s2: 0.0
  accel_bias_walk_m_s3: 0.0
  baro_noise_m: 0.0
