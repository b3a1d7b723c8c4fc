# error: robots\[0\]\.pose: robot 'r0' at \(6\.00, 1\.00\) does not fit inside the arena
robots: [{id: r0, pose: [6, 1, 0]}]
