# error: runtime\.host: 0\.0\.0\.0 is not a loopback address and the run does not sign its datagrams
runtime: {host: 0.0.0.0}
robots: [{id: r0, pose: [1, 1, 0], drive: agent}]
