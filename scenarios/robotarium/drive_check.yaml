# Two GRITSbot-class robots on open-loop scripts in the Robotarium arena: what the drive-train
# model does with the Robotarium's commands. r0 drives straight at 0.15 m/s, then is commanded
# 0.3 m/s, which the firmware saturates at the Robotarium's 0.2 m/s; r1 turns in place at 2 rad/s
# for 1.5 s (3 rad) and stops.
include: base.yaml
name: robotarium_drive_check
description: Straight run, saturated speed and a turn in place of the gritsbot model.
duration_s: 8
robots:
  - {id: r0, urdf: gritsbot, pose: [0.4, 0.6, 0.0], script: [[4, 0.15, 0.0], [2, 0.3, 0.0]]}
  - {id: r1, urdf: gritsbot, pose: [2.4, 1.4, 0.0], script: [[1.5, 0.0, 2.0]]}
expect:
  - {metric: series.robots.r0.speed_mps, op: ">", value: 0.135, when: eventually, before_s: 0.25,
     message: "r0 reaches 90 % of its 0.15 m/s within 0.25 s"}
  - {metric: series.robots.r0.speed_mps, op: ">", value: 0.1455, after_s: 0.5, before_s: 4.0,
     message: "r0 holds 0.15 m/s within 3 %"}
  - {metric: series.robots.r0.speed_mps, op: "<", value: 0.1545, after_s: 0.5, before_s: 4.0,
     message: "r0 holds 0.15 m/s within 3 %"}
  - {metric: series.robots.r0.speed_mps, op: ">", value: 0.194, when: eventually, before_s: 5.0,
     message: "commanded 0.3 m/s, r0 reaches the 0.2 m/s top speed"}
  - {metric: robots.*.peak_speed_mps, op: "<", value: 0.205, message: "the firmware saturates speed at the Robotarium's 0.2 m/s"}
  - {metric: series.robots.r0.y_m, op: ">", value: 0.597, message: "r0 drives straight: under 3 mm of drift over 1 m"}
  - {metric: series.robots.r0.y_m, op: "<", value: 0.603, message: "r0 drives straight: under 3 mm of drift over 1 m"}
  - {metric: final_poses.r1.2, op: ">", value: 2.91, message: "r1 turns 3 rad (1.5 s at 2 rad/s) within 3 %"}
  - {metric: final_poses.r1.2, op: "<", value: 3.09, message: "r1 turns 3 rad (1.5 s at 2 rad/s) within 3 %"}
  - {metric: robots.r1.distance_travelled_m, op: "<", value: 0.005, message: "r1 turns in place, about its axle"}
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact}
