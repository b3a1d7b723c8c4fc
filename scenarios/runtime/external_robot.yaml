# One robot whose agent is an outside program (hardware-in-the-loop style): the run waits up to
# runtime.external_wait_s for it to say HELLO on the simulator's port (from endpoints.json),
# then sends it SENSOR and the thesis mocap packets on port 47310 and waits for its COMMANDs.
# The second robot has a spawned agent. docs/protocol.md is all an outside program needs.
name: external_robot
description: r0 is driven by an external program on UDP port 47310; r1 by a spawned agent.
seed: 3
duration_s: 20
robots:
  - id: r0
    pose: [1.0, 1.0, 0.2]
    drive: external
    agent: {port: 47310}
  - id: r1
    pose: [4.0, 4.0, 3.0]
    drive: agent
    agent:
      controller: waypoint
      params: {waypoints: [[3.0, 3.5], [4.0, 4.0]], cycle: true}
runtime: {external_wait_s: 60}
