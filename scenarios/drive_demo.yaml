# Three robots in the thesis arena with its two obstacles, each on an open-loop script:
# a square-ish loop, a spin in place, and a straight run that ends against an obstacle.
name: drive_demo
description: Three scripted robots in the thesis 5 m x 5 m arena with its two obstacles.
seed: 1
duration_s: 20
arena: {size_m: [5.0, 5.0]}
obstacles:
  - {id: o1, position_m: [1.9, 2.2], radius_m: 0.15}
  - {id: o2, position_m: [3.1, 4.3], radius_m: 0.15}
robots:
  - id: r0
    pose: [0.6, 0.6, 0.0]
    script: [[4, 0.4, 0.0], [2, 0.0, 1.0], [4, 0.4, 0.0], [2, 0.0, 1.0], [4, 0.4, 0.0], [2, 0.0, 1.0]]
  - id: r1
    pose: [4.0, 1.0, 1.5708]
    script: [[6, 0.0, 1.5], [6, 0.3, 0.4], [6, 0.3, -0.4]]
  - id: r2
    pose: [0.8, 2.2, 0.0]
    script: [[8, 0.3, 0.0], [4, -0.2, 0.0], [6, 0.3, 0.6]]
# What the run shows (`testbed test` checks it; `testbed run` prints each line at the end).
expect:
  - {metric: series.robots.r2.contacts, op: ">=", value: 1, when: eventually, before_s: 3.0,
     message: "r2's straight run ends against obstacle o1 (at about 2.8 s)"}
  - {metric: robots.r0.contacts, op: "<=", value: 1, message: "r0's open-loop square drifts and grazes o1 once (about 9.7 s): a script has no feedback"}
  - {metric: robots.r1.contacts, op: "==", value: 0, message: r1's spin and arcs touch nothing}
  - {metric: series.robots.r0.speed_mps, op: ">", value: 0.36, when: eventually, before_s: 2.0,
     message: "r0 reaches 90 % of its 0.4 m/s within 2 s"}
  - {metric: robots.*.peak_speed_mps, op: "<", value: 0.5, message: no robot exceeds the firmware's v_max}
