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
