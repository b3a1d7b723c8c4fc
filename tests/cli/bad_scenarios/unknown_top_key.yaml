# error: robot: unknown key
robot: {id: r0}
robots: [{id: r0, pose: [1, 1, 0]}]
