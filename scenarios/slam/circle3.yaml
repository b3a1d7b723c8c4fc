# multistep3.yaml's run with the circle planner: a fixed turn rate, radius 2 m (no planning).
include: multistep3.yaml
name: slam_circle3
description: Active EKF-SLAM, 3 beacons, circular path (no planning).
slam: {planner: circle}
