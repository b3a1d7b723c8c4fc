# An outside program drives a robot (hardware-in-the-loop style): r0 has `drive: external`, and
# the run starts its program itself (`agent.command`, run_outside.py beside this file), which
# drives it with the smallest example's controller through testbed.agent_sdk, over UDP, as a
# program on another machine would (a free port, which the program reads from endpoints.json).
# r0's agent.controller and params say what that program runs: the SDK builds the controller
# with these params, and the run knows its declared series (distance_m) before it starts.
# r1 has the run's own agent with the same controller.
name: outside_agent
seed: 5
duration_s: 20
robots:
  - id: r0
    pose: [1.0, 1.0, 0.0]
    drive: external
    agent:
      controller: go_to_point:GoToPoint
      params: {goal_m: [3.5, 1.5]}
      command: ["{python}", run_outside.py]
  - id: r1
    pose: [1.0, 3.5, 0.0]
    drive: agent
    agent:
      controller: go_to_point:GoToPoint
      params: {goal_m: [3.5, 3.0]}
python_path: [../smallest]
runtime: {external_wait_s: 120}
expect:
  - {metric: final_poses.r0.0, op: ">", value: 3.4, message: the outside program drove r0 to its goal}
  - {metric: final_poses.r0.1, op: "<", value: 1.6}
  - {metric: series.robots.r0.distance_m, op: "<", value: 0.06, when: eventually, message: its VALUES reached the recorder}
  - {metric: series.robots.r1.distance_m, op: "<", value: 0.06, when: eventually, message: r1 reaches its own}
  - {metric: robots.r0.agent.commands_received, op: ">=", value: 1990, message: r0's COMMANDs came from outside every tick}
