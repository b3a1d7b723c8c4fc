# error: robots\[0\]\.agent\.settle_s: 0\.05 s is shorter than 10 control periods
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {settle_s: 0.05}}]
