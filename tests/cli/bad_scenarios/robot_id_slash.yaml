# error: robots\[0\]\.id: expected 1-64 letters.*got 'a/b'
robots: [{id: a/b, pose: [1, 1, 0]}]
