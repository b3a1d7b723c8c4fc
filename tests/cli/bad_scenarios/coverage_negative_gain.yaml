# error: robots\[0\]\.agent\.params\.k_c: expected greater than 0, got -1
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {k_c: -1}}}]
