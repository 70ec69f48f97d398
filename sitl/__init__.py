"""SITL: the simulated quadrotor (pure plant, sensors, disturbances) and its MAVLink bridge."""
