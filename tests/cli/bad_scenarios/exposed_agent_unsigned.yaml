# error: robots\[0\]\.agent\.host: 192\.168\.1\.20 is not a loopback address
robots: [{id: r0, pose: [1, 1, 0], drive: external, agent: {host: 192.168.1.20, port: 41000}}]
