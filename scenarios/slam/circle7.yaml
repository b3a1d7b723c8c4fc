# multistep7.yaml's run with the circle planner.
include: multistep7.yaml
name: slam_circle7
description: Active EKF-SLAM, 7 beacons, circular path (no planning).
slam: {planner: circle}
