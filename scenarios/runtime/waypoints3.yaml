# Three robots with waypoint controllers in the thesis arena, on the full stack: simulator,
# mocap (overhead camera over UDP in the thesis packet format) and one agent process per robot
# (Kalman fusion of encoders, gyro and mocap; PI go-to-point control), in lockstep.
name: waypoints3
description: Three agent-driven robots visiting waypoints around the thesis obstacles.
seed: 7
duration_s: 30
obstacles:
  - {id: o1, position_m: [1.9, 2.2], radius_m: 0.15}
  - {id: o2, position_m: [3.1, 4.3], radius_m: 0.15}
robots:
  - id: r0
    pose: [0.6, 0.6, 0.3]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[4.2, 0.8], [4.2, 3.0], [0.8, 3.6]]}
  - id: r1
    pose: [4.4, 4.4, -2.5]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[3.8, 3.4], [1.0, 3.8], [0.7, 1.2]]}
  - id: r2
    pose: [2.5, 1.0, 1.57]
    drive: agent
    agent:
      controller: waypoint
      params: {region: [0.5, 4.5, 0.5, 4.5], min_step_m: 1.0}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact}
  - {metric: robots.*.agent.deadline_misses, op: "==", value: 0, message: "lockstep: every COMMAND in time"}
  - {metric: robots.*.agent.halts, op: "==", value: 0}
  - {metric: series.robots.*.estimation_error_m, op: "<", value: 0.05, after_s: 2.0, message: "the agents' Kalman estimate stays within 5 cm of the truth"}
  - {metric: robots.*.distance_travelled_m, op: ">", value: 0.5, message: every robot drives}
