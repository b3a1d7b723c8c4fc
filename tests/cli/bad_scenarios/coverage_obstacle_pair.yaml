# error: robots\[0\]\.agent\.params\.obstacle_pairs\.o7: no obstacle 'o7'
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {obstacle_pairs: {o7: {R_m: 2}}}}}]
