# error: expect\[0\]: 'none' can only be compared with == or !=, not <
robots:
  - {id: r0, pose: [1, 1, 0], drive: agent}
expect:
  - {metric: robots.r0.agent.halt_reason_at_end, op: "<", value: none}
