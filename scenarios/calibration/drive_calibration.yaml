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
expect:
  - {metric: robots.r0.contacts, op: "==", value: 0}
  - {metric: series.robots.r0.speed_mps, op: ">", value: 0.27, after_s: 1.5, before_s: 6.5, message: "the straight segment holds 0.3 m/s within 10 %"}
  - {metric: series.robots.r0.y_m, op: "<", value: 2.51, before_s: 6.67, message: "it drives straight: under 1 cm of drift over 2 m"}
  - {metric: series.robots.r0.y_m, op: ">", value: 2.49, before_s: 6.67, message: "it drives straight: under 1 cm of drift over 2 m"}
