# Zhou & Roumeliotis's robot experiment (paper section VII) on the full stack.
# The paper's frame is shifted by (1, 1) m into the arena: the target starts at (0.23, 0.16) and
# the sensors at (0.20, 1.69) and (2.34, 0.17) in the paper's frame. The simulator measures the
# target (distance and bearing, sigma 0.05 m / 0.05 rad) from the true poses every 0.5 s and sends
# the measurements over UDP; s1's agent is the fusion centre: EKF + Gauss-Seidel relaxation,
# then a GOAL to every sensor, which drives there with the waypoint controller within v_max.
name: tracking_two_sensors
description: Active target tracking, two distance-and-bearing sensor robots, paper's robot experiment.
seed: 0
duration_s: 30
robots:
  - id: target
    urdf: target
    role: target
    pose: [1.23, 1.16, 0.2]
    script: [[60, 0.1, 0.02]]   # about 0.1 m/s on a gentle arc
  - &sensor
    id: s1
    role: sensor
    drive: agent
    pose: [1.20, 2.69, -1.0]
    agent:
      controller: waypoint
      # Goals are at most v_max * 0.5 s = 6 cm apart: a small arrival radius, and a speed gain
      # that reaches v_max a few centimetres out.
      params: {goals: messages, k_v_per_s: 8.0, arrive_radius_m: 0.01, near_radius_m: 0.1}
    # rho is kept about the true target: the planner's keep-out about the prediction is rho plus
    # 3 sigma of the prediction and the robot's lag behind its last goal (the defaults, as the
    # paper's footnote asks; rho_margin_sigmas: 0 and rho_margin_lag: false give the paper's planner).
    tracking: {measures: distance_bearing, sigma_d_m: 0.05, sigma_theta_rad: 0.05, rho_m: 1.0, v_max_mps: 0.12}
  - <<: *sensor
    id: s2
    pose: [3.34, 1.17, 2.5]
tracking:
  enabled: true
  target: target
  fusion: s1
  period_s: 0.5
  # The paper's value is garbled in its text (a negative power of ten); 1e-4 gives its steady-state
  # sigma (0.022 m per axis here, paper about 0.02 m; 1e-3 gives 0.027 m) and a mean NEES nearer 2.
  q: 0.0001
  x0: [1.0, 1.0, 0.0, 0.0]          # the paper's x_T(0|0) = 0: 0.28 m from the truth
  p0_diag: [0.1, 0.1, 0.01, 0.01]
  method: gsr
expect:
  - {metric: series.tracking.error_m, op: "<", value: 0.1, after_s: 5.0, message: "the target estimate stays within 0.1 m once converged (paper: below 0.05 m most of the run)"}
  - {metric: tracking.inside_3sigma_fraction, op: ">=", value: 0.95, message: "the truth is inside the 3-sigma ellipse (a consistent filter)"}
  - {metric: tracking.mean_nees, op: "<", value: 4.0, message: "mean NEES near 2 (2 degrees of freedom): the covariance is not overconfident"}
  - {metric: tracking.mean_nees, op: ">", value: 0.5, message: "... nor far too cautious"}
  - {metric: tracking.min_distance_to_target_m.*, op: ">=", value: 1.0, message: "the sensors keep rho = 1 m from the true target"}
  - {metric: robots.*.contacts, op: "==", value: 0}
