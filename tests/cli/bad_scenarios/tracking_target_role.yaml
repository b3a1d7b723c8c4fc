# error: tracking\.target: 's' must have role target
tracking: {enabled: true, target: s}
robots: [{id: t, pose: [1, 1, 0], role: target}, {id: s, pose: [3, 3, 0], role: sensor, drive: agent, agent: {controller: waypoint, params: {goals: messages}}}]
