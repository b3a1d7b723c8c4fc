# error: robots\[0\]\.agent\.params\.heading: expected 'resultant', 'thesis_angle_sum' or 'thesis_dsp'
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {heading: north}}}]
