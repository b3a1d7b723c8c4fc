# error: tracking: no robot with role sensor
tracking: {enabled: true}
robots: [{id: t, pose: [1, 1, 0], role: target}]
