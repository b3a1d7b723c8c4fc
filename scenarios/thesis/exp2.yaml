# Experiment 2: heterogeneous coverage gains 1.5e-4, 4.5e-4, 3.0e-4. Thesis result: still stuck.
include: base.yaml
name: thesis_exp2
description: "Thesis Experiment 2: coverage gains 1.5e-4, 4.5e-4, 3.0e-4."
robots:
  - {id: r1, pose: [0.6, 0.6, 0.8], drive: agent, agent: {controller: coverage, params: {k_c: 1.5e-4}}}
  - {id: r2, pose: [1.8, 0.6, 1.2], drive: agent, agent: {controller: coverage, params: {k_c: 4.5e-4}}}
  - {id: r3, pose: [0.6, 1.8, 0.3], drive: agent, agent: {controller: coverage, params: {k_c: 3.0e-4}}}
