# error: nope\.yaml: cannot read scenario file
include: nope.yaml
robots: [{id: r0, pose: [1, 1, 0]}]
