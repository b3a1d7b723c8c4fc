# Experiment 4: robot 1 senses the whole domain (R = 5 sqrt(2) m) and ignores the other robots
# (no robot avoidance, no proximity; obstacle avoidance kept). Thesis result: satisfactory
# coverage, e < 0.001, reached at T = 489.936 s. tools/run_thesis.py prints ours next to it.
# The thesis disagrees with itself on robot 1's sensing peak: its text says M1 = 1/5, its DSP
# listing sets M[i] = 1.0/10.0, and its result matches the listing (a robot of peak 1/5 covers
# the domain in about half the time). This file takes the listing's 1/10, like the other values
# the project takes from the code; exp4_text_peak.yaml is the text's 1/5.
include: base.yaml
name: thesis_exp4
description: "Thesis Experiment 4: robot 1 senses the whole domain and ignores the other robots."
duration_s: 600
robots:
  - id: r1
    pose: [0.6, 0.6, 0.8]
    drive: agent
    sensing: {peak: 0.1, radius_m: 7.0710678}
    agent: {controller: coverage, params: {avoid_robots: false, proximity: false}}
  - {id: r2, pose: [1.8, 0.6, 1.2], drive: agent, agent: {controller: coverage}}
  - {id: r3, pose: [0.6, 1.8, 0.3], drive: agent, agent: {controller: coverage}}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact with robots or obstacles}
  - {metric: series.coverage.error, op: "<", value: 0.001, when: eventually, before_s: 489.9,
     message: "coverage is satisfactory (e < 0.001) by the thesis's 489.9 s"}
