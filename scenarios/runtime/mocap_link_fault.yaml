# The thesis's Experiment 5 fault on the full stack: robot r1 loses its mocap link at t = 8 s
# (its packets stop; the others keep theirs). Its agent halts it 0.5 s later (the thesis's
# 500 ms rule) while r0 and r2 carry on. metrics.json: r1's halts and halt reason.
name: mocap_link_fault
description: Three waypoint robots; r1's mocap link breaks at 8 s and its agent halts it.
include: waypoints3.yaml
duration_s: 15
mocap:
  link_faults:
    - {robot: r1, start_s: 8.0}
