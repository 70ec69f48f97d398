"""The autopilot process: command line and config, lifecycle (serve, shutdown, signals), the sim link's hot
path with its IMU watch, the ground pump and dispatch, and the records (flight log, the ULog per arming, step
timing, link stats).

Contract: may import every other package; nothing imports it. Its parts receive their collaborators as
arguments; none holds the ``Daemon``.
"""
