# error: slam\.speed_mps: 0\.8 m/s is above the SLAM robot's firmware limit robots\[0\]\.model\.firmware\.v_max_mps \(0\.5 m/s\)
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}], speed_mps: 0.8}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
