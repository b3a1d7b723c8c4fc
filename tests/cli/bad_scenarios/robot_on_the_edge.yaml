# error: robots\[0\]\.pose: .*does not fit inside the arena
robots: [{id: r0, pose: [0.1, 2, 0]}]
