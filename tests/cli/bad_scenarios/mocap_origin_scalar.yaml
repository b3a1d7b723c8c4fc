# error: mocap\.origin_in_arena_m: expected \[x, y\]
mocap: {origin_in_arena_m: 3}
robots: [{id: r0, pose: [1, 1, 0]}]
