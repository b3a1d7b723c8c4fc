# error: robots\[0\]\.script: a script only drives a robot with drive: script
robots: [{id: r0, pose: [1, 1, 0], drive: agent, script: [[1, 0.1, 0]]}]
