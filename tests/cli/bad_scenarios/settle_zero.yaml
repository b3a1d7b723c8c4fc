# error: robots\[0\]\.agent\.settle_s: expected greater than 0, got 0
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {settle_s: 0}}]
