# The same three waypoint robots in realtime mode: every process paces itself on the wall clock
# (the simulator at the 100 Hz control rate, the mocap at 100 Hz of wall time). For
# hardware-in-the-loop work and timing faults; not bit-reproducible, unlike lockstep.
name: realtime
description: Three waypoint robots, realtime clock.
include: waypoints3.yaml
duration_s: 10
runtime: {clock: realtime}
# Realtime paces every process on the wall clock: a loaded machine can make it miss a deadline,
# so this checks the outcome, not the timing.
expect:
  - {metric: robots.*.contacts, op: "==", value: 0}
  - {metric: robots.*.agent.mocap_packets_received, op: ">", value: 0, message: the mocap stream reaches every agent}
  - {metric: series.robots.*.estimation_error_m, op: "<", value: 0.05, after_s: 2.0}
