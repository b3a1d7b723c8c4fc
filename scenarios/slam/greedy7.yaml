# multistep7.yaml's run with the greedy planner.
include: multistep7.yaml
name: slam_greedy7
description: Active EKF-SLAM, 7 beacons, greedy (one-step) planner.
slam: {planner: greedy}
