# Experiment 5 departs from the thesis (docs/coverage.md): robot 1, which drives waypoints and never
# avoids, touches robot 2 or 3 on 8 of 10 seeds under the thesis's avoidance value (0 inside r).
# The same scenario and seeds with the push kept inside r (inner_value: modified) on the two
# coverage robots: does it keep them clear of robot 1 over seeds? Its rows stand beside
# sweeps/thesis_seeds.yaml's exp5 rows on the coverage page (docs/coverage.md).
# In-process (bit-identical to the UDP lockstep run): one core a run.
#   testbed sweep sweeps/exp5_inner_value.yaml --out runs/sweeps/exp5_inner_value
scenarios:
  - ../scenarios/thesis/exp5.yaml
set:
  runtime.transport: inprocess
  robots.r2.agent.params.inner_value: modified
  robots.r3.agent.params.inner_value: modified
seeds: {start: 1, count: 10}
metrics:
  - coverage.final_coverage_error
  - coverage.time_inside_r_s
  - coverage.time_pair_beyond_R_hat_s
  - robots.*.min_distance_to_robot_m
  - robots.*.contacts
  - robots.*.time_outside_arena_s
recording: false
