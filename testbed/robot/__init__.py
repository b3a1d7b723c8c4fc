"""The robot's own hardware and firmware, as pure models (no PyBullet): motors, the inner PI
wheel-speed loop with the watchdog, encoders and the gyro. Vectorised over robots and sides:
arrays are shaped (N, 2) with columns [left, right]."""
