# error: obstacles\[1\]\.id: duplicate id 'o'
obstacles: [{id: o, position_m: [3, 3]}, {id: o, position_m: [4, 4]}]
robots: [{id: r0, pose: [1, 1, 0]}]
