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
