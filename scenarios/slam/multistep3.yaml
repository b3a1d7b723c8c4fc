# Active EKF-SLAM (SPEC section 8, the paper's Table I set-up) on the full stack: 3 beacons, 3 turn
# rates, 50 steps of T = 1 s. The paper's world is about 10 m across (beacons in [-5, 5]^2 m, a
# 4.5 m circle at 0.5 m/s); here lengths are halved to fit a 6 m x 6 m arena (one metre wider than
# the thesis's 5 m so that the planners' paths, which know no walls, stay inside it): 0.25 m/s,
# a 2 m circle about the arena centre, range noise 0.25 m, minimum range 0.5 m; angles, the turn
# rates and T stay the paper's. The robot stands still for the gyro calibration (2 s), then maps
# the beacons at t = 2 s (step 0) and plans every second until t = 52 s (step 50).
# The simulator measures range and bearing to each beacon from the true pose and sends them over
# UDP (BEACONS); the agent runs EKF-SLAM on its wheel odometry and gyro plus those, no mocap.
# circle3.yaml and greedy3.yaml are the same run with the other planners; *7.yaml: 7 beacons.
name: slam_multistep3
description: Active EKF-SLAM, 3 beacons, multi-step look-ahead planner (receding horizon 6).
seed: 0
duration_s: 52.5
arena: {size_m: [6, 6]}
robots:
  - id: r0
    drive: agent
    pose: [3.0, 1.0, 0.0]
    agent: {controller: slam}
slam:
  enabled: true
  beacons:
    - {id: b1, position_m: [1.5, 3.75]}
    - {id: b2, position_m: [4.25, 4.25]}
    - {id: b3, position_m: [3.5, 2.0]}
  sigma_range_m: 0.25
  sigma_bearing_rad: 0.017453
  min_range_m: 0.5
  period_s: 1.0
  speed_mps: 0.25
  planner: multistep
  turn_rates_radps: [-0.3, 0.0, 0.3]
  horizon_steps: 6
  circle_turn_rate_radps: 0.125     # radius 2 m about the arena centre (3, 3)
  sigma_speed_mps: 0.025
  sigma_turn_rate_radps: 0.02
