# error: tracking\.period_s: 0\.005 s is not a whole number of control periods
tracking: {enabled: true, period_s: 0.005}
robots: [{id: t, pose: [1, 1, 0], role: target}, {id: s, pose: [3, 3, 0], role: sensor, drive: agent, agent: {controller: waypoint, params: {goals: messages}}}]
