# multistep3.yaml's run with the greedy planner (one-step look-ahead).
include: multistep3.yaml
name: slam_greedy3
description: Active EKF-SLAM, 3 beacons, greedy (one-step) planner.
slam: {planner: greedy}
