# error: robots\[1\]\.pose: robot 'r1' overlaps robot 'r0' \(robots\[0\]\)
robots: [{id: r0, pose: [1, 1, 0]}, {id: r1, pose: [1.2, 1.1, 0.5]}]
