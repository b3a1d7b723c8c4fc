# Experiment 4 with the sensing peak of the thesis's text, M1 = 1/5, instead of its DSP listing's
# 1/10 (exp4.yaml): robot 1 covers twice as fast, and satisfactory coverage comes in about half
# the thesis's 489.9 s.
include: exp4.yaml
name: thesis_exp4_text_peak
description: "Thesis Experiment 4 with the text's sensing peak M1 = 1/5 (the listing has 1/10)."
robots:
  - id: r1
    pose: [0.6, 0.6, 0.8]
    drive: agent
    sensing: {peak: 0.2, radius_m: 7.0710678}
    agent: {controller: coverage, params: {avoid_robots: false, proximity: false}}
  - {id: r2, pose: [1.8, 0.6, 1.2], drive: agent, agent: {controller: coverage}}
  - {id: r3, pose: [0.6, 1.8, 0.3], drive: agent, agent: {controller: coverage}}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact with robots or obstacles}
  - {metric: series.coverage.error, op: "<", value: 0.001, when: eventually, before_s: 300.0,
     message: "coverage is satisfactory (e < 0.001) in about half the thesis's 489.9 s"}
