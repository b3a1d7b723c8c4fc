# The smallest controller of one's own (go_to_point.py, beside this file): one robot drives to
# a point and stops. `controller: module:Class` is found on python_path, here this file's folder.
name: go_to_point
seed: 1
duration_s: 20
robots:
  - id: r1
    pose: [1.0, 1.0, 0.0]
    drive: agent
    agent:
      controller: go_to_point:GoToPoint
      params: {goal_m: [3.5, 2.5]}
expect:
  - {metric: series.robots.r1.distance_m, op: "<", value: 0.06, when: eventually, before_s: 18, message: reaches the goal}
  - {metric: series.robots.r1.command_v_mps, op: "==", value: 0.0, after_s: 18, message: and stays there}
  - {metric: robots.r1.agent.fault, op: "==", value: null}
