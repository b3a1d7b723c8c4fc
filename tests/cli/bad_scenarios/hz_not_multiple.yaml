# error: physics\.hz \(1000\) must be a multiple of physics\.control_hz \(300\)
physics: {control_hz: 300}
robots: [{id: r0, pose: [1, 1, 0]}]
