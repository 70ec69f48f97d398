# The realistic vehicle: the idealised one's airframe (config/vehicle_ideal.yaml, the paper's quadrotor)
# with a real vehicle's imperfections, every one on: a 2212-class motor's torque limit, an ESC that
# brakes, a 4S LiPo that sags, rotor-synchronous vibration, IMU noise and bias walk, an ICM-42688-class
# chip's filter, internal rate and range, and bidirectional-DShot RPM telemetry. Every scenario flies it
# unless it names another file. Units are in the key names' schema (autopilot/core/vehicle.py); a source
# or a stated choice per line, the worked figures and the links in docs/vehicle.md.

# -- airframe: the same values as config/vehicle_ideal.yaml (the controller's model reads these) ---------
mass_kg: 1.033                 # paper sec 4
gravity_m_s2: 9.81             # paper sec 4
inertia_kg_m2: [0.00653, 0.00653, 0.010]  # paper sec 4 (Jxx = Jyy); Jzz: choice, ~1.5x for a 450 mm X
arm_length_m: 0.225            # choice: 450 mm class X frame
thrust_coef_n_s2: 8.0e-6       # choice: ~8 N per rotor at 1000 rad/s, a 10" prop (3.2:1 thrust to weight)
rotor_speed_max_rad_s: 1000.0  # choice: loaded top speed, 70 % of the 1426 rad/s no-load speed at 14.8 V
torque_coef_m: 0.016           # choice: k_m/k_f typical of 10" props
rotor_inertia_kg_m2: 2.0e-5    # choice: rotor + bell of a 2212 motor and a 10" prop
motor_time_constant_s: 0.025   # choice per paper-notes (~25 ms): the small-signal response
drag_coef_n_s2_m2: 0.0
ground_effect: false
rotor_radius_m: 0.127          # 10" prop

# -- IMU white noise and bias walk, per sample at 500 Hz (the levels of config/vehicle_noisy.yaml) -------
# ICM-42688-P datasheet: 2.8 mdps/sqrt(Hz) gyro, 70 ug/sqrt(Hz) accel, i.e. 0.0011 rad/s and 0.015 m/s^2
# per 500 Hz sample (density x sqrt(rate), as Gazebo's IMU plugin discretises); RotorS/PX4 Gazebo's
# ADIS16448 defaults give 0.0076 rad/s and 0.089 m/s^2. These sit between the two: a board-mounted
# consumer chip, not the bare die.
noise:
  gyro_noise_rad_s: 0.003
  gyro_bias_walk_rad_s2: 0.0005  # rad/s/sqrt(s): 13x ADIS16448's 3.9e-5 (a consumer MEMS gyro drifts more)
  accel_noise_m_s2: 0.05
  accel_bias_walk_m_s3: 0.002
  baro_noise_m: 0.05             # MS5611-class barometer: ~5 cm RMS at its highest oversampling

# -- motor and ESC: a 2212 920 Kv motor on a 20 A ESC (the DJI F450 class) ------------------------------
motor:
  kv_rpm_v: 920.0              # 2212/920KV (the issue's 2212 class): Kt = 60 / (2 pi Kv) = 0.0104 N m/A
  current_max_a: 20.0          # ESC / motor limit (DJI F450's ESCs: 18-30 A): Kt (I - I0) = 0.202 N m
  no_load_current_a: 0.5       # typical 2212 datasheet I0 (0.3-0.6 A at 10 V)
  esc_brake: true              # BLHeli_32 / AM32 / Bluejay "damped light" (complementary PWM) brakes

# -- battery: a 4S LiPo ---------------------------------------------------------------------------------
battery:
  cells: 4                     # 4S, 14.8 V nominal, 16.8 V full
  capacity_ah: 2.2             # choice: a 4S 2200 mAh pack (~240 g) fits a 1 kg 450 frame, ~7 min hover
  internal_resistance_ohm: 0.035  # 4 cells at ~6 mOhm (rchelicopterfun: 1-4 mOhm for large high-C cells) + leads
  charge_start: 0.8            # choice: a flip flown a minute or two into the flight, not on a fresh pack

# -- IMU chip: vibration, filter, sampling, range (ICM-42688-P) -----------------------------------------
imu:
  # ArduPilot "Measuring Vibration": VIBE (std of the accelerometer) below 15 m/s^2 is normal, below 30
  # acceptable. 4 rotors of amplitude A with random phases, each with a blade-pass tone at 0.5 A, give
  # A sqrt(4 (1 + 0.25) / 2) = 1.58 A per axis: 6 m/s^2 per rotor is ~9.5 m/s^2 at hover (89.6 Hz rotor,
  # 179 Hz blade-pass tone; ArduPilot's FFT guide: ~100 Hz on larger copters).
  vibration_accel_m_s2: 6.0
  vibration_gyro_rad_s: 0.02   # choice: 1.1 deg/s per rotor, ~1.8 deg/s RMS per axis at hover
  imbalance_spread: 0.3        # choice: each rotor's imbalance within 0.7-1.3 (props balanced by hand)
  blades: 2                    # two-blade 10" props
  blade_pass_ratio: 0.5        # choice: the blade-pass tone half the once-per-revolution tone
  lpf_hz: 536.0                # ICM-42688-P anti-alias filter (datasheet sec 5.3, GYRO_AAF_DELT 12)
  # PX4's driver runs the chip at 8 kHz (16 samples per 500 Hz output); a tone above 250 Hz folds into the
  # output as any decimation folds it. The filter costs the same at any rate (sitl/plant/imu_filter.py).
  internal_rate_hz: 8000.0
  gyro_range_rad_s: 34.9       # +-2000 deg/s full scale (a 26 rad/s flip is 1490 deg/s)
  accel_range_m_s2: 156.9      # +-16 g full scale (ArduPilot counts clipping at 16 g)

# -- ESC telemetry: rotor RPM as bidirectional DShot reports it (MAVLink ESC_STATUS) ---------------------
esc_telemetry:
  enabled: true                # BLHeli_32 >= 32.7, Bluejay, AM32: every DShot frame answered with eRPM
  rpm_noise: 10.0              # the 12-bit period report: ~0.25 % steps at hover (13 rpm), plus timing jitter
  delay_s: 0.002               # one 500 Hz output period: a report read now was measured during the last frame
