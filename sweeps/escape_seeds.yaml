# Past the thesis: its experiments 1-3 (three homogeneous robots, M = 12, R = 0.25 m, the
# obstacles) with every robot's coverage law given the escape from the stuck equilibrium
# (agent.params.escape, testbed.coverage.escape; its defaults), at full length over 10 seeds:
# the coverage page's escape table puts these rows beside sweeps/thesis_seeds.yaml's for the same experiments
# under the thesis's law. No boundary term: with its defaults it keeps the robots out of a strip
# along the edges and leaves more of the domain uncovered (docs/coverage.md).
# In-process (bit-identical to the UDP lockstep run): one core a run.
#   testbed sweep sweeps/escape_seeds.yaml --out runs/sweeps/escape_seeds
scenarios:
  - ../scenarios/thesis/exp1.yaml
  - ../scenarios/thesis/exp2.yaml
  - ../scenarios/thesis/exp3.yaml
set:
  runtime.transport: inprocess
  robots.r1.agent.params.escape: {}
  robots.r2.agent.params.escape: {}
  robots.r3.agent.params.escape: {}
seeds: {start: 1, count: 10}
metrics:
  - coverage.final_coverage_error
  - coverage.final_reachable_error          # over the nodes a robot can sense (testbed.coverage.reachable)
  - coverage.time_to_satisfactory_reachable_s
  - coverage.error_floor
  - coverage.time_inside_r_s
  - coverage.time_pair_beyond_R_hat_s
  - robots.*.min_distance_to_robot_m
  - robots.*.contacts
  - robots.*.time_outside_arena_s
recording: false
