# error: robots\[0\]\.agent\.params: r_m \(0\.5\) must be smaller than R_m \(0\.3\)
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {R_m: 0.3}}}]
