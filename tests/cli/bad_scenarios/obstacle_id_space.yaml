# error: obstacles\[0\]\.id: expected 1-64 letters
obstacles: [{id: 'my post', position_m: [3, 3]}]
robots: [{id: r0, pose: [1, 1, 0]}]
