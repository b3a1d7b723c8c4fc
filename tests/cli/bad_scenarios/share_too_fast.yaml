# error: robots\[0\]\.agent\.share_hz: 500\.0 must not exceed physics\.control_hz
robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {share_hz: 500}}]
