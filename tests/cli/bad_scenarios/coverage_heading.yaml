# error: robots\[0\]\.agent\.params\.heading: expected 'resultant' or 'thesis_angle_sum'
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {heading: north}}}]
