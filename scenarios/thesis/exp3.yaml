# Experiment 3: homogeneous gains, no proximity objective for robot 1. Thesis result: still stuck.
include: base.yaml
name: thesis_exp3
description: "Thesis Experiment 3: robot 1 has no proximity objective."
robots:
  - {id: r1, pose: [0.6, 0.6, 0.8], drive: agent, agent: {controller: coverage, params: {proximity: false}}}
  - {id: r2, pose: [1.8, 0.6, 1.2], drive: agent, agent: {controller: coverage}}
  - {id: r3, pose: [0.6, 1.8, 0.3], drive: agent, agent: {controller: coverage}}
