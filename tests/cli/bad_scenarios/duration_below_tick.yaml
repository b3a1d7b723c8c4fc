# error: duration_s: 0\.001 s is shorter than one control tick
duration_s: 0.001
robots: [{id: r0, pose: [1, 1, 0]}]
