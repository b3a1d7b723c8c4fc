# error: not valid YAML
robots: [{id: r0, pose: [1, 1, 0]
