# error: runtime\.clock: expected 'lockstep' or 'realtime'
runtime: {clock: fast}
robots: [{id: r0, pose: [1, 1, 0]}]
