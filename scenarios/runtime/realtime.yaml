# The same three waypoint robots in realtime mode: every process paces itself on the wall clock
# (the simulator at the 100 Hz control rate, the mocap at 100 Hz of wall time). For
# hardware-in-the-loop work and timing faults; not bit-reproducible, unlike lockstep.
name: realtime
description: Three waypoint robots, realtime clock.
include: waypoints3.yaml
duration_s: 10
runtime: {clock: realtime}
