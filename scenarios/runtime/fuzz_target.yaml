# The target of the fuzz harness (tools/fuzz_run.py): three agent-driven robots as in
# waypoints3, and r3, whose outside program is the harness itself. The harness drives r3
# correctly (signed, halted in place) and, from r3's own address and from a stranger's socket,
# sends hostile datagrams of every kind at every endpoint of the run; the trajectories must be
# those of the same run without them.
name: fuzz_target
description: Three waypoint robots and one outside program that floods the run with hostile datagrams.
seed: 7
duration_s: 10
obstacles:
  - {id: o1, position_m: [1.9, 2.2], radius_m: 0.15}
robots:
  - id: r0
    pose: [0.6, 0.6, 0.3]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[4.2, 0.8], [4.2, 3.0], [0.8, 3.6]]}
  - id: r1
    pose: [4.4, 4.4, -2.5]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[3.8, 3.4], [1.0, 3.8], [0.7, 1.2]]}
  - id: r2
    pose: [2.5, 1.0, 1.57]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[2.5, 3.0], [1.2, 2.0]]}
  - id: r3
    pose: [4.4, 2.5, 3.14]
    drive: external
    agent: {port: 47320}
runtime: {signing: {enabled: true}, external_wait_s: 120}
