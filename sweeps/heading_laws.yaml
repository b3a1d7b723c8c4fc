# Which heading law reproduces what the thesis describes? Its experiments 1-4 at full
# length under the two laws the coverage controller offers beside its default, the resultant
# vector: the thesis text's sum of desired angles (eq. 19-20) and its DSP listing's heading lines
# (testbed.coverage.unicycle.dsp_heading_control). The resultant's runs are those of
# sweeps/thesis_seeds.yaml (the same scenarios and seeds, its default law): the coverage page's table puts
# them beside these. Experiment 5 is left out: its robot 1 drives waypoints, and what it shows
# is the broken mocap link. The seeds draw the sensors' noise.
#   testbed sweep sweeps/heading_laws.yaml --out runs/sweeps/heading_laws
scenarios:                         # experiment 4 first: it decides (docs/coverage.md)
  - ../scenarios/thesis/exp4.yaml
  - ../scenarios/thesis/exp1.yaml
  - ../scenarios/thesis/exp2.yaml
  - ../scenarios/thesis/exp3.yaml
set: {runtime.transport: inprocess}
zip:
  robots.r1.agent.params.heading: [thesis_angle_sum, thesis_dsp]
  robots.r2.agent.params.heading: [thesis_angle_sum, thesis_dsp]
  robots.r3.agent.params.heading: [thesis_angle_sum, thesis_dsp]
seeds: [1, 2, 3]
metrics:
  - coverage.final_coverage_error
  - coverage.time_to_satisfactory_s
  - coverage.time_inside_r_s
  - coverage.time_pair_beyond_R_hat_s
  - robots.r1.distance_travelled_m     # experiment 4's wide-sensing robot: does it leave its corner?
  - contact_events
recording: false
