# Zhou & Roumeliotis's robot experiment (scenarios/tracking/two_sensors.yaml, 30 s) over 20 seeds:
# the paper's Gauss-Seidel relaxation (gsr) against random motion within v_max (rm). The seed
# draws the measurement noise, the gyros' and the camera's noise, and the random planner's moves.
# In-process (bit-identical to the UDP lockstep run, tests/runtime/test_runtime_inprocess.py): one core a run.
#   testbed sweep sweeps/tracking_seeds.yaml --out runs/sweeps/tracking_seeds
scenario: ../scenarios/tracking/two_sensors.yaml
set: {runtime.transport: inprocess}
seeds: {start: 0, count: 20}
grid:
  tracking.method: [gsr, rm]
metrics:                       # (tabulating others later: --resume re-tabulates without rerunning)
  - tracking.rms_error_second_half_m
  - tracking.steady_state_sigma_m.*
  - tracking.mean_nees
  - tracking.inside_3sigma_fraction
  - tracking.min_distance_to_target_m.*
recording: false
