# error: include_missing\.yaml: include: nope\.yaml: cannot read scenario file: No such file or directory \(looked for \S*nope\.yaml\)$
include: nope.yaml
robots: [{id: r0, pose: [1, 1, 0]}]
