# Two robots drive head-on into each other; the one with the stronger motors wins. Shows the
# torque limit at work (torque_limit_fraction in metrics.json) and robot-robot contact events.
name: push_contest
description: Head-on push between a strong and a weak robot.
seed: 0
duration_s: 8
robots:
  - id: strong
    pose: [1.5, 2.5, 0.0]
    script: [[8, 0.3, 0.0]]
    model: {motor: {stall_torque_nm: 0.3}}
  - id: weak
    pose: [3.5, 2.5, 3.14159265]
    script: [[8, 0.3, 0.0]]
    model: {motor: {stall_torque_nm: 0.12}}
expect:
  - {metric: contact_events, op: ">=", value: 1, message: the robots meet head-on}
  - {metric: final_poses.weak.0, op: ">", value: 2.95, message: "the stronger motor wins: the weak robot is pushed back 0.3 m past the meeting point"}
  - {metric: robots.weak.torque_limit_fraction, op: ">", value: 0.3, message: the weak motor is at its torque limit while pushed}
