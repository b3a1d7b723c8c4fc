"""The coverage controller's boundary term (agent.params.boundary): each arena edge's nearest
point is an obstacle of the avoidance objective, so a robot near an edge is pushed off it, and
one far from every edge is commanded exactly as without the term."""

import numpy as np

from testbed.control.base import Pose
from testbed.control.coverage import coverage_from_params, edge_points

CONTEXT = {"self_index": 0, "robot_ids": ["r0"], "sensing": {0: (12.0, 0.25)}, "obstacles": {}, "c_star": 40.0,
           "arena_m": (5.0, 5.0)}


def _command(pose, **params):
    c = coverage_from_params({**params, "context": CONTEXT}, None)
    c.compute(0.0, Pose(*pose), {})
    return c.compute(0.1, Pose(*pose), {})


def test_edge_points_are_the_nearest_points_of_the_edges():
    pts = edge_points(1.0, 4.0, (5.0, 6.0))
    assert {k: v.tolist() for k, v in pts.items()} == {"edge_x0": [0.0, 4.0], "edge_x1": [5.0, 4.0],
                                                      "edge_y0": [1.0, 0.0], "edge_y1": [1.0, 6.0]}


def test_a_robot_facing_a_near_edge_is_pushed_off_it():
    facing = (4.6, 2.5, 0.0)  # 0.4 m from x = 5, inside boundary_R_m = 0.75
    plain, walled = _command(facing), _command(facing, boundary=True)
    assert walled.v_mps < plain.v_mps - 0.05, (plain, walled)
    assert walled.v_mps < 0, "it still drives at the edge"


def test_far_from_every_edge_the_term_changes_nothing():
    centre = (2.5, 2.5, 0.7)
    assert _command(centre) == _command(centre, boundary=True)
