# error: robots\[0\]\.agent\.params\.speed_mps: unknown key \(Slam takes no parameters\)
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}]}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam, params: {speed_mps: 0.3}}}]
