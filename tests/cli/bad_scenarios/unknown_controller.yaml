# error: robots\[0\]\.agent\.controller: expected 'waypoint', 'idle', 'coverage' or 'slam'
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: pid}}]
