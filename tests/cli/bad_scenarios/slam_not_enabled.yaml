# error: robots\[0\]\.agent\.controller: the slam controller needs slam\.enabled: true
robots: [{id: r0, pose: [2, 1, 0], drive: agent, agent: {controller: slam}}]
