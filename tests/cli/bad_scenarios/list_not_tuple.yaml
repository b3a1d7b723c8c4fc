# error: arena\.size_m: expected \[width, height\]
arena: {size_m: 5}
robots: [{id: r0, pose: [1, 1, 0]}]
