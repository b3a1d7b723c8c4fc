# error: expect\[0\]: before_s \(5\.0\) must be after after_s \(10\.0\)
robots:
  - {id: r0, pose: [1, 1, 0]}
expect:
  - {metric: series.robots.r0.speed_mps, op: "<", value: 0.5, after_s: 10, before_s: 5}
