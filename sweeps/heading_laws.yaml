# Issue 14.2: which heading law reproduces what the thesis describes? Its experiments 1-4 at full
# length under the three laws the coverage controller offers: the resultant vector (the
# project's), the thesis text's sum of desired angles (eq. 19-20) and its DSP listing's heading
# lines (testbed.coverage.unicycle.dsp_heading_control). Experiment 5 is left out: its robot 1
# drives waypoints, and what it shows is the broken mocap link. The seeds draw the sensors' noise.
#   testbed sweep sweeps/heading_laws.yaml --out runs/sweeps/heading_laws
scenarios:
  - ../scenarios/thesis/exp1.yaml
  - ../scenarios/thesis/exp2.yaml
  - ../scenarios/thesis/exp3.yaml
  - ../scenarios/thesis/exp4.yaml
set: {runtime.transport: inprocess}
zip:
  robots.r1.agent.params.heading: [resultant, thesis_angle_sum, thesis_dsp]
  robots.r2.agent.params.heading: [resultant, thesis_angle_sum, thesis_dsp]
  robots.r3.agent.params.heading: [resultant, thesis_angle_sum, thesis_dsp]
seeds: [1, 2, 3]
metrics:
  - coverage.final_coverage_error
  - coverage.time_to_satisfactory_s
  - coverage.time_inside_r_s
  - coverage.time_pair_beyond_R_hat_s
  - robots.r1.distance_travelled_m     # experiment 4's wide-sensing robot: does it leave its corner?
  - contact_events
recording: false
