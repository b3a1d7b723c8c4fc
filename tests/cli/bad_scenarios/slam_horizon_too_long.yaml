# error: slam\.horizon_steps: 7 turn rates over 8 steps are 5764801 sequences per decision, above 200000
slam: {enabled: true, beacons: [{id: b1, position_m: [1, 3]}, {id: b2, position_m: [4, 4]}], turn_rates_radps: [-0.3, -0.2, -0.1, 0, 0.1, 0.2, 0.3], horizon_steps: 8}
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
