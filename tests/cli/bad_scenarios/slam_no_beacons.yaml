# error: slam\.beacons: expected at least one beacon
slam: {enabled: true}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
