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
expect:
  # The last frame is captured at 7.99 s; the agent halts once it is more than 0.5 s old (at its
  # 8.50 s tick), and its zero command acts during the next tick, which ends at 8.52 s.
  - {metric: series.robots.r1.command_v_mps, op: "==", value: 0.0, after_s: 8.525,
     message: "r1 is halted within 0.5 s of its last mocap frame, plus the tick every command takes to act"}
  - {metric: series.robots.r1.command_omega_radps, op: "==", value: 0.0, after_s: 8.525}
  - {metric: robots.r0.agent.halts, op: "==", value: 0, message: the other robots go on}
  - {metric: robots.r2.agent.halts, op: "==", value: 0, message: the other robots go on}
  - {metric: series.robots.r0.command_v_mps, op: ">", value: 0.05, when: eventually, after_s: 8.525, message: r0 still drives after the fault}
  - {metric: robots.*.contacts, op: "==", value: 0}
