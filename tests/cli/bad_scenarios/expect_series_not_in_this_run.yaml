# error: expect\[0\]\.metric: no run of this scenario has the time series 'series\.coverage\.error'
robots:
  - {id: r0, pose: [1, 1, 0]}
expect:
  - {metric: series.coverage.error, op: "<", value: 0.001, after_s: 10}
