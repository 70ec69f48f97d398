# A 5" racing quadrotor: UZH RPG's Agilicious "kingfisher" (Foehn et al., Science Robotics 2022,
# github.com/uzh-rpg/agilicious; the same numbers are in RotorPy's agilicious params and Flightmare's
# quadrotor model), wired as Betaflight numbers its outputs, with a racer's realistic imperfections.
# Its layout is not PX4's quad-X in two ways the rotor list below carries: the frame is wider than it
# is long (rotors at +-75 mm forward, +-100 mm sideways), and the outputs are in Betaflight's order.
# Units are in the key names' schema (autopilot/core/vehicle.py, autopilot/params/defs.py).

# -- airframe (Agilicious kingfisher.yaml) ------------------------------------------------------------
mass_kg: 0.752                 # kingfisher "mass"
gravity_m_s2: 9.81
inertia_kg_m2: [0.0025, 0.0021, 0.0043]  # kingfisher "inertia" (the frame is wider than long: Jxx > Jyy)
arm_length_m: 0.125            # |(0.075, 0.10)|: only used where no rotor list is given
thrust_coef_n_s2: 1.562522e-6  # kingfisher "thrust_map" c2 (T = c2 Omega^2)
rotor_speed_max_rad_s: 2332.0  # sqrt(thrust_max 8.5 N / c2): the kingfisher's per-motor thrust limit
torque_coef_m: 0.022           # kingfisher "kappa" (drag torque / thrust)
rotor_inertia_kg_m2: 5.64e-6   # kingfisher "motor_inertia"
motor_time_constant_s: 0.033   # kingfisher "motor_tau"
drag_coef_n_s2_m2: 0.0
ground_effect: false
rotor_radius_m: 0.0635         # 5" prop

# -- rotors by output index, as Betaflight's QUADX numbers them with its default "props in" ------------
# (Betaflight Configurator's motor diagram: 1 rear right, 2 front right, 3 rear left, 4 front left).
# Body FRD, metres: kingfisher "tbm_*" (FLU there: y flips sign). PX4's CA_ROTORn_PX/PY and KM's sign.
rotors:
  - {position_m: [-0.075,  0.10, 0.0], direction: cw}    # 1 rear right
  - {position_m: [ 0.075,  0.10, 0.0], direction: ccw}   # 2 front right
  - {position_m: [-0.075, -0.10, 0.0], direction: ccw}   # 3 rear left
  - {position_m: [ 0.075, -0.10, 0.0], direction: cw}    # 4 front left

# -- IMU noise: the same consumer chip as config/vehicle.yaml (sources there) ----------------------------
noise:
  gyro_noise_rad_s: 0.003
  gyro_bias_walk_rad_s2: 0.0005
  accel_noise_m_s2: 0.05
  accel_bias_walk_m_s3: 0.002
  baro_noise_m: 0.05

# -- motor and ESC: a 2306 2400 Kv racing motor on a 45 A ESC -----------------------------------------
motor:
  kv_rpm_v: 2400.0             # 2306/2400KV, the common 4S 5" motor: Kt = 60 / (2 pi Kv) = 0.00398 N m/A
  current_max_a: 45.0          # a 45 A 4-in-1 ESC: Kt (I - I0) = 0.175 N m
  no_load_current_a: 1.2       # typical 2306 datasheet I0 at 10 V
  esc_brake: true              # BLHeli_32 / Bluejay damped light

# -- battery: a 4S 1500 mAh racing pack ---------------------------------------------------------------
battery:
  cells: 4
  capacity_ah: 1.5
  internal_resistance_ohm: 0.02  # 4 cells at ~4 mOhm (high-C racing cells) + leads
  charge_start: 0.8

# -- IMU chip: as config/vehicle.yaml, with a racer's stiffer frame and faster rotors ----------------
imu:
  vibration_accel_m_s2: 4.0    # choice: a stiff carbon frame, soft-mounted flight controller
  vibration_gyro_rad_s: 0.02
  imbalance_spread: 0.3
  blades: 3                    # tri-blade 5" props
  blade_pass_ratio: 0.5
  lpf_hz: 258.0                # ICM-42688-P anti-alias filter as Betaflight sets it (its 42688 driver: 258 Hz)
  internal_rate_hz: 8000.0
  gyro_range_rad_s: 34.9
  accel_range_m_s2: 156.9

# -- ESC telemetry: bidirectional DShot, as every current racing ESC firmware has it --------------------
esc_telemetry:
  enabled: true
  rpm_noise: 10.0
  delay_s: 0.002
