"""The agent's state estimation: the thesis Kalman filter, yaw unwrapping, odometry, fusion.

Pure numpy/filterpy; driven by sensor samples and mocap poses with explicit times.
"""
