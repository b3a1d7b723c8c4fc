# error: expect\[0\]\.op: expected '<', '<=', '>', '>=', '==' or '!='
robots:
  - {id: r0, pose: [1, 1, 0]}
expect:
  - {metric: robots.r0.peak_speed_mps, op: "=<", value: 0.5}
