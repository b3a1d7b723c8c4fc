# error: robots\[0\]\.agent\.params\.pairs\.r9: no other robot 'r9'
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {pairs: {r9: {R_m: 2}}}}}]
