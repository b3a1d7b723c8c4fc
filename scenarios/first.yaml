# Your first scenario (the README and getting started walk it): two robots on the full stack (the simulator, the
# overhead-camera mocap over UDP, one agent process per robot fusing odometry, gyro and mocap)
# drive to their waypoints past an obstacle; `expect:` says what the run must show.
name: first
seed: 1
duration_s: 30
obstacles:
  - {id: post, position_m: [2.5, 2.5], radius_m: 0.15}
robots:
  - id: r1
    pose: [1.0, 1.0, 0.0]
    drive: agent
    agent: {controller: waypoint, params: {waypoints: [[4.0, 1.0], [4.0, 4.0]]}}
  - id: r2
    pose: [1.0, 4.0, -1.57]
    drive: agent
    agent: {controller: waypoint, params: {waypoints: [[1.0, 2.0], [3.5, 1.8]]}}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact}
  - {metric: series.robots.*.estimation_error_m, op: "<", value: 0.05, after_s: 2.0}
  - {metric: series.robots.r1.y_m, op: ">", value: 3.8, when: eventually, before_s: 30, message: r1 reaches its last waypoint}
