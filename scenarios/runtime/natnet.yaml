# The three waypoint robots with the mocap also serving NatNet, as OptiTrack Motive does: any
# NatNet client (Motive's own samples, a ROS mocap driver, `testbed mocap-bridge`) connects to
# the command port that DIR/endpoints.json names ("natnet") and gets every robot as a rigid body.
name: natnet
description: Three waypoint robots; the mocap serves NatNet 3.1 (Y-up, metres) beside the thesis packets.
include: waypoints3.yaml
duration_s: 10
mocap:
  natnet: {enabled: true}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact}
  - {metric: series.robots.*.estimation_error_m, op: "<", value: 0.05, after_s: 2.0, message: "the agents' estimate is unchanged by the NatNet server beside them"}
