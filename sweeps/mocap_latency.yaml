# What mocap latency does to safe coverage: thesis experiment 1 (three robots, two obstacles)
# for its first 60 s with the camera's frames published 0, 3, 10 and 30 frames late (0 to
# 300 ms at 100 Hz), 3 seeds each: the agents' estimation error, the coverage error and the
# closest approach between robots against the latency (docs/sweeps.md has the table).
# In-process (bit-identical to the UDP lockstep run, tests/runtime/test_runtime_inprocess.py): one core a run.
#   testbed sweep sweeps/mocap_latency.yaml --out runs/sweeps/mocap_latency
scenario: ../scenarios/thesis/exp1.yaml
set: {duration_s: 60, runtime.transport: inprocess}
seeds: [1, 2, 3]
grid:
  mocap.latency_frames: [0, 3, 10, 30]
metrics:
  - coverage.final_coverage_error
  - coverage.time_inside_r_s
  - robots.*.min_distance_to_robot_m
  - robots.r1.agent.estimation_rms_position_m   # the three agents' are alike
  - contact_events
recording: false
