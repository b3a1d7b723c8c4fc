# error: (?s)name: expected.*robots\[0\]\.pose: .*does not fit.*robots\[2\]\.pose: robot 'r2' overlaps robot 'r1'
name: 'bad name'
mocap: {latency_frames: -1}
robots: [{id: r0, pose: [9, 1, 0]}, {id: r1, pose: [2, 2, 0]}, {id: r2, pose: [2.1, 2, 0]}]
