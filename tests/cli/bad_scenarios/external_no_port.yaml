# error: robots\[0\]\.agent\.port: an external agent needs a fixed port
robots: [{id: r0, pose: [1, 1, 0], drive: external}]
