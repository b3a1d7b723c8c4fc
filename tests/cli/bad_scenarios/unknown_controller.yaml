# error: robots\[0\]\.agent\.controller: expected 'waypoint', 'idle' or 'coverage'
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: pid}}]
