# error: expect\[0\]: after_s, before_s and when apply to time series \(series\.\*\) only
robots:
  - {id: r0, pose: [1, 1, 0]}
expect:
  - {metric: robots.r0.peak_speed_mps, op: "<", value: 0.5, after_s: 10}
