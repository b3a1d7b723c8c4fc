# The target-tracking layout of Zhou & Roumeliotis's robot experiment, scripted:
# the target robot (red, with a mast) drives a slow arc at about 0.1 m/s; the two sensor robots
# stand at the paper's start positions. A later issue gives the sensors their planner.
name: target_and_sensors
description: Target robot on a slow arc, two idle sensor robots at the paper's start positions.
seed: 0
duration_s: 30
robots:
  - {id: target, urdf: target, role: target, pose: [2.5, 2.0, 0.0], script: [[30, 0.1, 0.05]]}
  - {id: s1, role: sensor, drive: idle, pose: [0.20, 1.69, 0.0]}
  - {id: s2, role: sensor, drive: idle, pose: [2.34, 0.17, 1.5708]}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0}
  - {metric: series.robots.target.speed_mps, op: ">", value: 0.08, after_s: 2.0, message: "the target keeps its 0.1 m/s arc"}
  # Idle robots stay put: they settle by under 2 mm when dropped onto the floor, then hold.
  - {metric: series.robots.s1.x_m, op: "<", value: 0.205, message: idle sensor robots stay within 5 mm of their start}
  - {metric: series.robots.s1.x_m, op: ">", value: 0.195}
  - {metric: series.robots.s2.y_m, op: "<", value: 0.175}
  - {metric: series.robots.s2.y_m, op: ">", value: 0.165}
