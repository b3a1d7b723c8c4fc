robots: [{id: ré, pose: [1, 1, 0]}]
