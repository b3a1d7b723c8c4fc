# error: name: expected 1-64 letters
name: "a\0b"
robots: [{id: r0, pose: [1, 1, 0]}]
