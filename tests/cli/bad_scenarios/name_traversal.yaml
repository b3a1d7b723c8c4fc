# error: name: expected 1-64 letters.*got '\.\./\.\./x'
name: ../../x
robots: [{id: r0, pose: [1, 1, 0]}]
