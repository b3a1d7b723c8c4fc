# error: robots\[0\]\.agent\.controller: unknown controller 'pid': not an installed name \(coverage, idle, slam, waypoint\) and not an import path module:Class
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: pid}}]
