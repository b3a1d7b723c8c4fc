# Experiment 5: no obstacles; robot 1 drives to random waypoints with a PI go-to-point
# controller; robots 2 and 3 run safe coverage control. Late in the run robot 2 loses its mocap
# link (the thesis's broken connection between the robot and the streaming script): its agent
# halts it (500 ms rule) and it no longer avoids robot 1, which keeps driving.
include: base.yaml
name: thesis_exp5
description: "Thesis Experiment 5: robot 1 on random waypoints, robot 2's mocap link breaks late."
obstacles: []
mocap:
  link_faults:
    - {robot: r2, start_s: 400.0}
robots:
  - id: r1
    pose: [0.6, 0.6, 0.8]
    drive: agent
    agent: {controller: waypoint, params: {region: [0.4, 4.6, 0.4, 4.6], min_step_m: 1.0}}
  - {id: r2, pose: [1.8, 0.6, 1.2], drive: agent, agent: {controller: coverage}}
  - {id: r3, pose: [0.6, 1.8, 0.3], drive: agent, agent: {controller: coverage}}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact with robots or obstacles}
  - {metric: coverage.time_inside_r_s, op: "==", value: 0.0, message: "no pair ever inside r (0.5 m)"}
  - {metric: series.robots.r2.command_v_mps, op: "==", value: 0.0, after_s: 400.525,
     message: "r2 is halted within 0.5 s of losing its mocap link at 400 s"}
  - {metric: series.robots.r3.command_v_mps, op: "!=", value: 0.0, when: eventually, after_s: 400.525, message: r3 goes on covering}
