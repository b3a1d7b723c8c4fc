# A multi-robot law of one's own (lloyd.py): four robots spread over the thesis arena by Lloyd's
# algorithm, each recording the team's locational cost; the cost falls and the robots settle at
# their cells' centroids. Open the recording's Values tab for the costs, the arena for each
# robot's cell (heat map) and centroid (point).
name: lloyd
seed: 2
duration_s: 24
arena: {size_m: [5.0, 5.0]}
robot_model:
  firmware: {v_max_mps: 0.3}
robots:
  - {id: r1, pose: [1.0, 1.0, 0.0], drive: agent, agent: {controller: "lloyd:Lloyd", settle_s: 1.0}}
  - {id: r2, pose: [1.6, 1.2, 1.0], drive: agent, agent: {controller: "lloyd:Lloyd", settle_s: 1.0}}
  - {id: r3, pose: [1.1, 1.8, 2.0], drive: agent, agent: {controller: "lloyd:Lloyd", settle_s: 1.0}}
  - {id: r4, pose: [1.9, 1.9, -1.0], drive: agent, agent: {controller: "lloyd:Lloyd", settle_s: 1.0}}
expect:
  - {metric: robots.*.contacts, op: "==", value: 0, message: no contact}
  # Bunched in a corner the cost is 109 m^4; the best four robots can do in the 5 m square is
  # 26.0 m^4 (four 2.5 m squares, 2 * 2.5 * 2.5^3 / 12 each). This run is below 27 at 13 s and
  # ends at 26.07; the robots are within 5 cm of their centroids from 16 s.
  - {metric: series.robots.r1.cost_m4, op: "<", value: 27.0, when: eventually, before_s: 20, message: the team spreads out to near the optimum}
  - {metric: series.robots.*.to_centroid_m, op: "<", value: 0.05, after_s: 19, message: each robot settles at its centroid}
