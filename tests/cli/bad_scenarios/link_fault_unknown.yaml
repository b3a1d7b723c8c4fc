# error: mocap\.link_faults\[0\]\.robot: no robot 'r5'
mocap: {link_faults: [{robot: r5, start_s: 1}]}
robots: [{id: r0, pose: [1, 1, 0]}]
