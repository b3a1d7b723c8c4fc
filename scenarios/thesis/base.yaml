# The thesis's coverage experiments, shared setup; on its own it is Experiment 1.
# Three homogeneous robots cover the 5 m x 5 m square with safe coverage control (avoidance of
# each other and of the two obstacles, proximity within R-hat), on the full stack: simulator,
# overhead-camera mocap over UDP, one agent process per robot (Kalman fusion + controller).
# Thesis parameters: R = 1.0, r = 0.5, k_hat = 1.25, R_hat = 3.0 (code), gamma_a = 0.025,
# gamma_p = 0.075, delta = 2, M = 12, R_sense = 0.25, k_c = 1.5e-4, C* = 40, k_omega = 1, k = 0.2.
name: thesis_base
description: Thesis coverage setup (Experiment 1 defaults).
seed: 1
duration_s: 500
obstacles:
  - {id: o1, position_m: [1.9, 2.2], radius_m: 0.15}
  - {id: o2, position_m: [3.1, 4.3], radius_m: 0.15}
coverage: {enabled: true, cells: 160, c_star: 40.0}
# 500 s runs: time series at 10 Hz are plenty for the thesis's figures and keep the recording
# at about 26 MB (measured, exp1 at full length: 12 MB of it are the global and per-robot
# coverage maps, every 2 s); at the default 50 Hz it is about 40 MB.
outputs: {record_hz: 10}
robots:
  - {id: r1, pose: [0.6, 0.6, 0.8], drive: agent, agent: {controller: coverage}}
  - {id: r2, pose: [1.8, 0.6, 1.2], drive: agent, agent: {controller: coverage}}
  - {id: r3, pose: [0.6, 1.8, 0.3], drive: agent, agent: {controller: coverage}}
# The thesis's safety claims; an experiment that adds its own expectations restates these
# (a list in a file replaces the included one).
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact with robots or obstacles}
  - {metric: coverage.time_inside_r_s, op: "==", value: 0.0, message: "no pair ever inside r (0.5 m)"}
