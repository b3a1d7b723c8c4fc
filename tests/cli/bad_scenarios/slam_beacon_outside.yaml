# error: slam\.beacons\[1\]\.position_m: beacon 'b2' at \(7\.00, 4\.00\) is outside the arena \[0, 5\] x \[0, 5\] m
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [7, 4]}]}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
