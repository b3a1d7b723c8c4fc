# Experiment 1: the defaults, three homogeneous robots. Thesis result: safe, proximity held, the
# robots settle in a stuck equilibrium and the coverage stays incomplete.
include: base.yaml
name: thesis_exp1
description: "Thesis Experiment 1: homogeneous robots, default parameters."
