# error: robots\[0\]\.agent\.kalman\.q_diag: expected positive variances
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {kalman: {q_diag: [1, -1, 1]}}}]
