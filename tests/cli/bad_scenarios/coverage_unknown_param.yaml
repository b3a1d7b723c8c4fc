# error: robots\[0\]\.agent\.params\.k_cover: unknown key
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {k_cover: 1}}}]
