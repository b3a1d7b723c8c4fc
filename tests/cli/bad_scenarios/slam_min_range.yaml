# error: slam: min_range_m \(3\.0\) must be below max_range_m \(2\.0\)
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}], min_range_m: 3, max_range_m: 2}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
