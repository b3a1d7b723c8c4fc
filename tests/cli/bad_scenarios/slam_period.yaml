# error: slam\.period_s: 0\.255 s is not a whole number of control periods
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}], period_s: 0.255}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
