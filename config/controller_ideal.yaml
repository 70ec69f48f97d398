# The controller of the idealised vehicle (config/vehicle_ideal.yaml, the paper's): config/controller.yaml
# without the gyro filters. The paper's IMU is ideal, with no vibration to filter, and a filter's lag costs
# the sec 4.1 disturbance estimate (ISE 0.94 with the realistic profile's 25 Hz low-pass, against the
# paper-reproduction limit 0.8). On a real airframe the filters are the airframe's tuning, as PX4's
# IMU_GYRO_CUTOFF is; every other key is config/controller.yaml's (autopilot/params/defs.py has them all).
altitude:        # as config/controller.yaml
  pos_p_1_s: 1.5
  vel_p_1_s: 6.0
gyro_filter:
  cutoff_hz: 0.0     # IMU_GYRO_CUTOFF 0: no low-pass
  rpm_harmonics: 0   # IMU_GYRO_DNF_EN 0: no rotor-speed notches
