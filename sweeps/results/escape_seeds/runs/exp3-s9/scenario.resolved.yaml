name: thesis_exp3
description: 'Thesis Experiment 3: robot 1 has no proximity objective.'
seed: 9
duration_s: 500.0
physics:
  hz: 1000
  control_hz: 100
  solver_iterations: 10
  cone_friction: false
  gravity_mps2: 9.81
arena:
  size_m:
  - 5.0
  - 5.0
  walls: false
obstacles:
- id: o1
  position_m:
  - 1.9
  - 2.2
  radius_m: 0.15
- id: o2
  position_m:
  - 3.1
  - 4.3
  radius_m: 0.15
robot_model:
  motor:
    stall_torque_nm: 0.25
    no_load_speed_radps: 15.0
  firmware:
    kp: 2.0
    ki: 10.0
    k_turn: 3.0
    track_width_eff_m: 0.29
    v_max_mps: 0.5
    omega_max_radps: 3.0
    watchdog_s: 0.5
    speed_filter_tau_s: 0.02
  encoder:
    counts_per_m: 633.2020997375328
  gyro:
    bias_radps: 0.02
    noise_density_radps_rthz: 0.005
    bias_walk_radps_rts: 0.0001
  traction:
    lateral_friction: 1.0
    anisotropic:
    - 1.0
    - 0.3
    - 1.0
robots:
- id: r1
  urdf: robot
  role: robot
  pose:
  - 0.6
  - 0.6
  - 0.8
  drive: agent
  script: []
  model:
    motor:
      stall_torque_nm: 0.25
      no_load_speed_radps: 15.0
    firmware:
      kp: 2.0
      ki: 10.0
      k_turn: 3.0
      track_width_eff_m: 0.29
      v_max_mps: 0.5
      omega_max_radps: 3.0
      watchdog_s: 0.5
      speed_filter_tau_s: 0.02
    encoder:
      counts_per_m: 633.2020997375328
    gyro:
      bias_radps: 0.02
      noise_density_radps_rthz: 0.005
      bias_walk_radps_rts: 0.0001
    traction:
      lateral_friction: 1.0
      anisotropic:
      - 1.0
      - 0.3
      - 1.0
  agent:
    controller: coverage
    params:
      proximity: false
      escape: {}
    host: 127.0.0.1
    port: 0
    settle_s: 2.0
    halt_after_s: 0.5
    yaw_gate_rad: 0.25
    share_hz: 10.0
    kalman:
      q_diag:
      - 0.0001
      - 0.0001
      - 0.0001
      r_diag:
      - 1.0
      - 1.0
      - 1.0
    mocap_gate:
      chi2: 16.27
      sigma_m: 0.01
      sigma_rad: 0.02
      drift_m: 0.05
      drift_rad: 0.05
      latency_s: 0.05
      relock_after: 50
      relock_frames: 10
      relock_step_m: 0.05
      relock_step_rad: 0.1
  sensing:
    peak: 12.0
    radius_m: 0.25
  tracking:
    measures: distance_bearing
    sigma_d_m: 0.05
    sigma_theta_rad: 0.05
    range_m: .inf
    rho_m: 1.0
    rho_margin_sigmas: 3.0
    rho_margin_lag: true
    v_max_mps: 0.12
- id: r2
  urdf: robot
  role: robot
  pose:
  - 1.8
  - 0.6
  - 1.2
  drive: agent
  script: []
  model:
    motor:
      stall_torque_nm: 0.25
      no_load_speed_radps: 15.0
    firmware:
      kp: 2.0
      ki: 10.0
      k_turn: 3.0
      track_width_eff_m: 0.29
      v_max_mps: 0.5
      omega_max_radps: 3.0
      watchdog_s: 0.5
      speed_filter_tau_s: 0.02
    encoder:
      counts_per_m: 633.2020997375328
    gyro:
      bias_radps: 0.02
      noise_density_radps_rthz: 0.005
      bias_walk_radps_rts: 0.0001
    traction:
      lateral_friction: 1.0
      anisotropic:
      - 1.0
      - 0.3
      - 1.0
  agent:
    controller: coverage
    params:
      escape: {}
    host: 127.0.0.1
    port: 0
    settle_s: 2.0
    halt_after_s: 0.5
    yaw_gate_rad: 0.25
    share_hz: 10.0
    kalman:
      q_diag:
      - 0.0001
      - 0.0001
      - 0.0001
      r_diag:
      - 1.0
      - 1.0
      - 1.0
    mocap_gate:
      chi2: 16.27
      sigma_m: 0.01
      sigma_rad: 0.02
      drift_m: 0.05
      drift_rad: 0.05
      latency_s: 0.05
      relock_after: 50
      relock_frames: 10
      relock_step_m: 0.05
      relock_step_rad: 0.1
  sensing:
    peak: 12.0
    radius_m: 0.25
  tracking:
    measures: distance_bearing
    sigma_d_m: 0.05
    sigma_theta_rad: 0.05
    range_m: .inf
    rho_m: 1.0
    rho_margin_sigmas: 3.0
    rho_margin_lag: true
    v_max_mps: 0.12
- id: r3
  urdf: robot
  role: robot
  pose:
  - 0.6
  - 1.8
  - 0.3
  drive: agent
  script: []
  model:
    motor:
      stall_torque_nm: 0.25
      no_load_speed_radps: 15.0
    firmware:
      kp: 2.0
      ki: 10.0
      k_turn: 3.0
      track_width_eff_m: 0.29
      v_max_mps: 0.5
      omega_max_radps: 3.0
      watchdog_s: 0.5
      speed_filter_tau_s: 0.02
    encoder:
      counts_per_m: 633.2020997375328
    gyro:
      bias_radps: 0.02
      noise_density_radps_rthz: 0.005
      bias_walk_radps_rts: 0.0001
    traction:
      lateral_friction: 1.0
      anisotropic:
      - 1.0
      - 0.3
      - 1.0
  agent:
    controller: coverage
    params:
      escape: {}
    host: 127.0.0.1
    port: 0
    settle_s: 2.0
    halt_after_s: 0.5
    yaw_gate_rad: 0.25
    share_hz: 10.0
    kalman:
      q_diag:
      - 0.0001
      - 0.0001
      - 0.0001
      r_diag:
      - 1.0
      - 1.0
      - 1.0
    mocap_gate:
      chi2: 16.27
      sigma_m: 0.01
      sigma_rad: 0.02
      drift_m: 0.05
      drift_rad: 0.05
      latency_s: 0.05
      relock_after: 50
      relock_frames: 10
      relock_step_m: 0.05
      relock_step_rad: 0.1
  sensing:
    peak: 12.0
    radius_m: 0.25
  tracking:
    measures: distance_bearing
    sigma_d_m: 0.05
    sigma_theta_rad: 0.05
    range_m: .inf
    rho_m: 1.0
    rho_margin_sigmas: 3.0
    rho_margin_lag: true
    v_max_mps: 0.12
runtime:
  clock: lockstep
  transport: inprocess
  host: 127.0.0.1
  sim_port: 0
  recorder_port: 0
  tick_timeout_s: 5.0
  silent_after_misses: 4
  startup_timeout_s: 30.0
  external_wait_s: 60.0
  sim_silent_s: 30.0
  signing:
    enabled: false
    key: run
    key_env: TESTBED_SIGNING_KEY
    replay_window_s: 60.0
  allow_unsigned_exposure: false
mocap:
  camera:
    height_m: 4.0
    hfov_deg: 80.0
    resolution_px: 2048
    pixel_noise_px: 0.3
    quantisation_px: 1.0
  origin_in_arena_m: null
  rotation_rad: 0.0
  flip_y: false
  latency_frames: 0
  frame_dropout_prob: 0.0
  trackable_dropout_prob: 0.0
  link_faults: []
  stalls: []
  corruptions: []
  extra_destinations: []
  port: 0
  natnet:
    enabled: false
    host: 127.0.0.1
    command_port: 0
    data_port: 0
    multicast_group: null
    version: '3.1'
    up_axis: y
    units: m
    client_timeout_s: 10.0
    max_clients: 16
coverage:
  enabled: true
  cells: 160
  c_star: 40.0
  satisfactory_error: 0.001
  error_normaliser: grid
  record_every_s: 2.0
tracking:
  enabled: false
  target: null
  fusion: null
  period_s: 0.5
  q: 0.001
  x0:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  p0_diag:
  - 1.0
  - 1.0
  - 0.04
  - 0.04
  method: gsr
slam:
  enabled: false
  beacons: []
  sigma_range_m: 0.25
  sigma_bearing_rad: 0.017453
  max_range_m: .inf
  min_range_m: 0.5
  fov_rad: 6.283185307179586
  period_s: 1.0
  speed_mps: 0.25
  planner: multistep
  turn_rates_radps:
  - -0.3
  - 0.0
  - 0.3
  circle_turn_rate_radps: 0.125
  horizon_steps: 6
  sigma_speed_mps: 0.025
  sigma_turn_rate_radps: 0.02
  pose_var0:
  - 0.0001
  - 0.0001
  - 1.0e-05
  k_heading_per_s: 2.0
outputs:
  recording: false
  record_hz: 10.0
  flush_every_s: 5.0
expect:
- metric: robots.*.contacts
  op: ==
  value: 0.0
  after_s: null
  before_s: null
  when: always
  message: no contact with robots or obstacles
- metric: coverage.time_inside_r_s
  op: ==
  value: 0.0
  after_s: null
  before_s: null
  when: always
  message: no pair ever inside r (0.5 m)
