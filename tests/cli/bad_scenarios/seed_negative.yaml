# error: seed: expected greater than or equal to 0, got -3
seed: -3
robots: [{id: r0, pose: [1, 1, 0]}]
