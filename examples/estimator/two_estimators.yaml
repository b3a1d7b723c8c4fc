# An estimator of one's own (complementary.py) beside the default one, in one recording: two
# robots drive the same square, r1 on the thesis's Kalman fusion, r2 on the complementary
# filter. The recording's "Estimation error" plot has both; metrics.json has each robot's
# estimation RMS.
name: two_estimators
seed: 4
duration_s: 30
robots:
  - id: r1
    pose: [1.0, 1.0, 0.0]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[2.0, 1.0], [2.0, 2.0], [1.0, 2.0], [1.0, 1.0]], cycle: true}
      settle_s: 1.0
  - id: r2
    pose: [3.0, 3.0, 0.0]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[4.0, 3.0], [4.0, 4.0], [3.0, 4.0], [3.0, 3.0]], cycle: true}
      estimator: complementary:Complementary
      estimator_params: {gain: 0.2, settle_s: 1.0}
expect:
  - {metric: robots.*.distance_travelled_m, op: ">", value: 3.0, message: both drive their square}
  - {metric: series.robots.*.estimation_error_m, op: "<", value: 0.05, after_s: 2, message: both estimates stay within 5 cm}
  - {metric: robots.*.agent.fault, op: "==", value: null}
