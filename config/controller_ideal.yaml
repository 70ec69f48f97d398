# The controller of the idealised vehicle (config/vehicle_ideal.yaml, the paper's): config/controller.yaml
# tuned for rotors that do what the paper's do. No gyro filters: the paper's IMU is ideal, with no vibration
# to filter, and a filter's lag costs the sec 4.1 disturbance estimate (ISE 0.94 with the realistic profile's
# 25 Hz low-pass, against the paper-reproduction limit 0.8). The deadbeat lead and no lag estimate: the
# model's lag is the plant's exactly. On a real airframe these are the airframe's tuning, as PX4's
# IMU_GYRO_CUTOFF is; every other key is config/controller.yaml's (autopilot/params/defs.py has them all).
altitude:        # as config/controller.yaml
  pos_p_1_s: 1.5
  vel_p_1_s: 6.0
gyro_filter:
  cutoff_hz: 0.0     # IMU_GYRO_CUTOFF 0: no low-pass
  rpm_harmonics: 0   # IMU_GYRO_DNF_EN 0: no rotor-speed notches
adrc:
  motor_lead_tau_s: 0.0  # the deadbeat lead: rotors that accelerate as hard as asked reach the target in a step
  motor_lead_gain_max: 0.0  # unbounded (MOT_LEAD_GMAX 0): a noiseless IMU gives the deadbeat lead nothing to chatter on
  estimate_lag: false    # the lag is told exactly (25 ms, or none on the lag-free scenarios)
  tone_lag_s: 0.025      # a locked tone led across the whole lag, as the paper-reproduction limits were set with
flip_ff_preview_s: 0.008  # rotors that answer in a step need less preview than the realistic ones' 15 ms
