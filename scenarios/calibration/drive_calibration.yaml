# A calibration run for one robot: 2 m straight, stop, then turn in place at 0.5, 1 and 2 rad/s.
# Compare the recording's yaw_rate plot with the commands, or run tools/calibrate_drive.py
# for the figures as JSON.
name: drive_calibration
description: Straight-line and turn-in-place calibration segments for one robot.
seed: 0
duration_s: 22
robots:
  - id: r0
    pose: [1.0, 2.5, 0.0]
    script:
      - [6.67, 0.3, 0.0]
      - [1.0, 0.0, 0.0]
      - [4.0, 0.0, 0.5]
      - [1.0, 0.0, 0.0]
      - [4.0, 0.0, 1.0]
      - [1.0, 0.0, 0.0]
      - [4.0, 0.0, 2.0]
