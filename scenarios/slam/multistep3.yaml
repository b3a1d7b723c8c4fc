# Active EKF-SLAM (the paper's Table I set-up) on the full stack: 3 beacons, 3 turn
# rates, 50 steps of T = 1 s. The paper's world is about 10 m across (beacons in [-5, 5]^2 m, a
# 4.5 m circle at 0.5 m/s); here lengths are halved: 0.25 m/s, a 2 m circle about the arena
# centre, range noise 0.25 m, minimum range 0.5 m; the bearing noise (1 degree) and T stay the
# paper's (tools/reproduce_slam.py's choices). The robot stands still for the gyro calibration (2 s), then maps
# the beacons at t = 2 s (step 0) and plans every second until t = 52 s (step 50).
# Two departures, measured on this robot: the turn rates span [-0.15, 0.15] rad/s, not the
# paper's [-0.3, 0.3]: the skid-steer robot slips sideways in tighter turns (13 mm/s at 0.25 rad/s,
# under 1 mm/s up to 0.15 rad/s), which the unicycle model (S 18) of the filter and the planners
# does not know, and the filter became inconsistent (NEES / M about 12 with greedy and multi-step);
# with the gentler turns the planners' paths are wider, so the arena is 8 m x 8 m (the camera
# raised to 5 m to cover it; the SLAM robot does not use the mocap anyway).
# The simulator measures range and bearing to each beacon from the true pose and sends them over
# UDP (BEACONS); the agent runs EKF-SLAM on its wheel odometry and gyro plus those, no mocap.
# circle3.yaml and greedy3.yaml are the same run with the other planners; *7.yaml: 7 beacons.
name: slam_multistep3
description: Active EKF-SLAM, 3 beacons, multi-step look-ahead planner (receding horizon 6).
seed: 0
duration_s: 52.5
arena: {size_m: [8, 8]}
mocap: {camera: {height_m: 5.0}}
robots:
  - id: r0
    drive: agent
    pose: [4.0, 2.0, 0.0]
    agent: {controller: slam}
slam:
  enabled: true
  beacons:
    - {id: b1, position_m: [2.5, 4.75]}
    - {id: b2, position_m: [5.25, 5.25]}
    - {id: b3, position_m: [4.5, 3.0]}
  sigma_range_m: 0.25
  sigma_bearing_rad: 0.017453
  min_range_m: 0.5
  period_s: 1.0
  speed_mps: 0.25
  planner: multistep
  turn_rates_radps: [-0.15, 0.0, 0.15]
  horizon_steps: 6
  circle_turn_rate_radps: 0.125     # radius 2 m about the arena centre (4, 4)
  sigma_speed_mps: 0.025
  sigma_turn_rate_radps: 0.02
# What the run shows (every SLAM scenario includes this file; multistep7.yaml restates it with 7).
expect:
  - {metric: slam.beacons_mapped, op: "==", value: 3, message: every beacon is mapped}
  - {metric: slam.nees_per_state_mean, op: "<", value: 4.0, message: "the filter stays close to consistent (NEES/M 1 expected; 1.4-2.8 measured)"}
  - {metric: slam.robot_final_error_m, op: "<", value: 0.15, message: "SLAM holds the robot within 15 cm (dead reckoning drifts 0.26-0.59 m)"}
  - {metric: robots.r0.contacts, op: "==", value: 0}
  - {metric: robots.r0.time_outside_arena_s, op: "==", value: 0.0, message: the path stays inside the arena}
