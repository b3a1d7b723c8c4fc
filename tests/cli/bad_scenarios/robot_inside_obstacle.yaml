# error: robots\[0\]\.pose: robot 'r0' .*overlaps obstacle 'o1'
obstacles: [{id: o1, position_m: [1, 1], radius_m: 0.2}]
robots: [{id: r0, pose: [1, 1, 0]}]
