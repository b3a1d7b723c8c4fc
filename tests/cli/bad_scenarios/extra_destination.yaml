# error: mocap\.extra_destinations: .*expected 'host:port'
mocap: {extra_destinations: [localhost]}
robots: [{id: r0, pose: [1, 1, 0]}]
