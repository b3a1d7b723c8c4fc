# error: robots\[1\]\.agent\.controller: only one robot may run the slam controller \(also robots\[0\]\)
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}]}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}, {id: r1, pose: [4, 1, 0], drive: agent, agent: {controller: slam}}]
