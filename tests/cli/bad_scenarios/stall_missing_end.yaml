# error: mocap\.stalls\[0\]\.end_s: required key is missing
mocap: {stalls: [{start_s: 1}]}
robots: [{id: r0, pose: [1, 1, 0]}]
