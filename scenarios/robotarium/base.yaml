# The Robotarium's arena and robot model, for scenarios that `include: base.yaml` (on its own: one
# idle robot in the middle). Every robot entry of such a scenario sets `urdf: gritsbot` itself:
# the model lives on each robot (robots[].urdf), not in robot_model, and a list in the including
# file replaces this one's.
#
# Figures from the Robotarium's Python simulator (rps.robotarium_abc.ARobotarium, 2.x): robot
# diameter 0.11 m, wheel radius 0.016 m, wheel separation 0.11 m, 0.2 m/s top speed, wheel
# speed at most 0.2 / 0.016 = 12.5 rad/s, turn rate at most 2 (0.016 / 0.11) 12.5 = 3.64 rad/s,
# a 30 Hz control loop, a 3.2 m x 2 m arena in coordinates centred on the arena.
name: robotarium_base
description: The Robotarium's 3.2 m x 2 m arena with one idle GRITSbot-class robot (assets/urdf/gritsbot.urdf).
seed: 0
duration_s: 5
# 33 physics steps per 30 Hz tick: about 1 kHz for the firmware, as the thesis robots have.
physics: {hz: 990, control_hz: 30}
# The arena frame has a corner at the origin; the mocap frame's origin is the arena centre by
# default (mocap.origin_in_arena_m), so mocap poses are the Robotarium's centred coordinates,
# x in [-1.6, 1.6] and y in [-1, 1]. Walls on its edges: a robot that leaves it meets one.
arena: {size_m: [3.2, 2.0], walls: true}
robot_model:
  # No-load 15 rad/s (0.24 m/s at the wheel) leaves the PI loop headroom above the 12.5 rad/s a
  # wheel needs at the Robotarium's top speed. The stall torque of 0.008 N m pushes a wheel with
  # 0.5 N: 3.3 m/s^2 for the 0.3 kg robot, from 0 to 0.18 m/s (90 % of top speed) in about
  # 0.14 s, brisk but not instant, and well inside traction (each wheel carries about 1.33 N).
  motor: {stall_torque_nm: 0.008, no_load_speed_radps: 15.0}
  # The Robotarium's limits, saturated by the firmware. The gains are fitted to this robot's
  # fast plant (0.3 kg, 16 mm wheels): steps from 0.05 to 0.2 m/s and from 1 to 3.6 rad/s
  # settle within 3 % in 0.2 s with under 5 % overshoot. The loop turns 2 k_turn / (1 + 2 k_turn)
  # = 0.8 of `turn` (see firmware in docs/scenarios.md), so track_width_eff_m is the 0.11 m
  # geometric track over 0.8: a two-wheel robot does not scrub, its effective track is its track.
  firmware: {kp: 4.0, ki: 60.0, k_turn: 2.0, track_width_eff_m: 0.1375, v_max_mps: 0.2, omega_max_radps: 3.64,
             speed_filter_tau_s: 0.005}
  # 28 counts per motor revolution through a 100.37:1 gearbox: 2810.4 counts per turn of a
  # 0.016 m wheel, 2 pi 0.016 = 0.1005 m of travel.
  encoder: {counts_per_m: 27955.17}
  # Full friction sideways too (a skid-steer robot needs less, to scrub): a wheel that rolls
  # does not slide along its axle, and turning in place asks no sliding of it.
  traction: {lateral_friction: 1.0, anisotropic: [1.0, 1.0, 1.0]}
mocap:
  # 2.5 m above the centre with a 75 degree field of view: the plate plane is seen over
  # +-1.80 m, the arena is +-1.6 m x +-1 m, so a plate on the arena's edge is still whole in the
  # image; 1.8 mm per pixel, and 0.3 px of corner noise is about 0.5 mm on the floor.
  # The plate is the GRITSbot's (assets/urdf/gritsbot.urdf): 0.08 m, its top 0.060 m up.
  camera: {height_m: 2.5, hfov_deg: 75.0, resolution_px: 2048, pixel_noise_px: 0.3, quantisation_px: 1.0,
           plate_side_m: 0.08, plate_height_m: 0.060}
# Recorded at the control rate: the default 50 Hz is above the 30 Hz loop.
outputs: {record_hz: 30}
robots:
  - {id: r0, urdf: gritsbot, pose: [1.6, 1.0, 0.0], drive: idle}
# True of every run in this arena, so a scenario that includes this file (and states its own
# expectations, which replace these) or a Robotarium session keeps it.
expect:
  - {metric: robots.*.time_outside_arena_s, op: "==", value: 0.0, message: "the walls keep every robot inside the arena"}
