# multistep3.yaml with 7 beacons (the three and four more) and 7 turn rates, as the paper's
# Table I pairs them; the receding horizon is 3 (7^3 = 343 sequences per decision).
include: multistep3.yaml
name: slam_multistep7
description: Active EKF-SLAM, 7 beacons, multi-step look-ahead planner (receding horizon 3).
slam:
  beacons:
    - {id: b1, position_m: [2.5, 4.75]}
    - {id: b2, position_m: [5.25, 5.25]}
    - {id: b3, position_m: [4.5, 3.0]}
    - {id: b4, position_m: [2.0, 2.5]}
    - {id: b5, position_m: [6.0, 3.5]}
    - {id: b6, position_m: [3.5, 6.0]}
    - {id: b7, position_m: [6.1, 6.1]}
  turn_rates_radps: [-0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15]
  horizon_steps: 3
expect:
  - {metric: slam.beacons_mapped, op: "==", value: 7, message: every beacon is mapped}
  - {metric: slam.nees_per_state_mean, op: "<", value: 4.0, message: "the filter stays close to consistent (NEES/M 1 expected)"}
  - {metric: slam.robot_final_error_m, op: "<", value: 0.15, message: "SLAM holds the robot within 15 cm"}
  - {metric: robots.r0.contacts, op: "==", value: 0}
  - {metric: robots.r0.time_outside_arena_s, op: "==", value: 0.0, message: the path stays inside the arena}
