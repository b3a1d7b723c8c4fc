# error: slam: no robot runs the slam controller
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}]}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: idle}}]
