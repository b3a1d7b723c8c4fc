# error: slam\.turn_rates_radps: expected distinct turn rates, got \[-0\.3, 0\.0, 0\.0\]
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}], turn_rates_radps: [-0.3, 0, 0]}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
