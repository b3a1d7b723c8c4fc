# error: slam\.beacons\[1\]\.id: duplicate id 'b1' \(also slam\.beacons\[0\]\)
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b1, position_m: [4, 4]}]}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
