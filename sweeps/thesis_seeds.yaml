# The thesis's five coverage experiments at full length (500 s) over 10 seeds each: the seed
# draws the gyros' noise and bias walk and the camera's noise.
# The runs are in-process (runtime.transport inprocess: the same agent and mocap nodes inside the
# simulator's process, bit-identical to the UDP lockstep run, tests/runtime/test_runtime_inprocess.py),
# so each takes one core instead of two and two run at once on 2 cores.
# 50 full-length runs are still hours on 2 cores: a sweep for a bigger machine or a Ray cluster
# (`--backend ray --address HOST:PORT`), and --resume continues it where it stopped.
#   testbed sweep sweeps/thesis_seeds.yaml --out runs/sweeps/thesis_seeds
scenarios:
  - ../scenarios/thesis/exp1.yaml
  - ../scenarios/thesis/exp2.yaml
  - ../scenarios/thesis/exp3.yaml
  - ../scenarios/thesis/exp4.yaml
  - ../scenarios/thesis/exp5.yaml
set: {runtime.transport: inprocess}
seeds: {start: 1, count: 10}
metrics:
  - coverage.final_coverage_error
  - coverage.time_to_satisfactory_s
  - coverage.time_inside_r_s
  - coverage.time_pair_beyond_R_hat_s
  - robots.*.min_distance_to_robot_m
  - robots.*.contacts
  - robots.*.time_outside_arena_s
recording: false
