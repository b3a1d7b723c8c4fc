# error: robots: expected a list
robots: {id: r0}
