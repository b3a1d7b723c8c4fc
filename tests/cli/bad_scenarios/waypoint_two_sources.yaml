# error: robots\[0\]\.agent\.params: waypoint controller: give exactly one of
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: waypoint, params: {waypoints: [[1, 1]], region: [0, 1, 0, 1]}}}]
