# error: robots\[1\]\.pose: robot 'r1' .*overlaps obstacle 'post'
obstacles: [{id: post, position_m: [2.25, 2.0], radius_m: 0.15}]
robots: [{id: r0, pose: [1, 1, 0]}, {id: r1, pose: [2, 2, 0]}]
