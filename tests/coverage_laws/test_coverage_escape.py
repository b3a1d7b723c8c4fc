"""The escape from the stuck equilibrium (testbed.coverage.escape): when a robot's map stops
growing it heads for the nearest uncovered node of its Voronoi cell, clear of obstacles, and the
safety part of the law is untouched."""

import numpy as np
import pytest

from testbed.coverage.controller import CoverageController
from testbed.coverage.escape import EscapeLaw, EscapeParams
from testbed.coverage.grid import Grid
from testbed.coverage.maps import CoverageMap
from testbed.coverage.params import ControllerParams

GRID = Grid(n_rows=11, n_cols=11, spacing_m=0.5)  # 5 m x 5 m, nodes every 0.5 m
K_C = 1.5e-4


def _map(covered_below_x=None):
    m = CoverageMap(GRID, 40.0)
    if covered_below_x is not None:
        m.values[:, GRID.x_m < covered_below_x] = 40.0
    return m


def test_a_growing_map_is_left_to_the_coverage_law():
    law = EscapeLaw(EscapeParams(stall_s=1.0))
    m, grad = _map(), np.array([3.0, -1.0])
    for k in range(30):
        m.values.flat[k] = 40.0  # a node more each step: the map grows
        assert np.array_equal(law.step(0.1, [1.0, 1.0], grad, m, K_C), grad)
    assert law.goal is None and law.escapes == 0


def test_a_stall_sends_the_robot_to_the_nearest_uncovered_node_at_the_escape_speed():
    law = EscapeLaw(EscapeParams(stall_s=1.0, speed_mps=0.1))
    m = _map(covered_below_x=2.2)  # x < 2.2 covered: the nearest uncovered nodes are at x = 2.5
    grad = np.zeros(2)
    out = [law.step(0.1, [1.0, 2.0], grad, m, K_C) for _ in range(11)]  # the window: from the first step on
    assert all(np.array_equal(o, grad) for o in out[:10]), "escaped before the window was full"
    np.testing.assert_allclose(law.goal, [2.5, 2.0])
    np.testing.assert_allclose(out[-1] * K_C, [0.1, 0.0])  # k_c b_c: a pull of 0.1 m/s towards it
    assert law.escapes == 1


def test_the_goal_is_in_the_robots_voronoi_cell_and_clear_of_obstacles():
    m = _map(covered_below_x=2.2)
    # The nearest uncovered node, (2.5, 2.5), is nearer to the peer: this robot takes the nearest
    # of those nearer to itself.
    me, peer = np.array([1.0, 2.6]), np.array([2.0, 3.0])
    law = EscapeLaw(EscapeParams(stall_s=0.5))
    for _ in range(7):
        law.step(0.1, me, np.zeros(2), m, K_C, peers_m={1: peer})
    np.testing.assert_allclose(law.goal, [2.5, 0.0])
    assert np.hypot(*(law.goal - me)) <= np.hypot(*(law.goal - peer))
    # An obstacle at (2.5, 1.2): no goal within 0.6 m of its centre.
    law = EscapeLaw(EscapeParams(stall_s=0.5, clearance_m=0.6), obstacles_m={"o1": [2.5, 1.2]})
    for _ in range(7):
        law.step(0.1, [1.0, 1.0], np.zeros(2), m, K_C)
    np.testing.assert_allclose(law.goal, [2.5, 0.5])  # not (2.5, 1.0), the nearest without it
    # A goal is beyond what the robot covers standing where it is (its sensing radius).
    law = EscapeLaw(EscapeParams(stall_s=0.5), sensing_radius_m=1.6)
    for _ in range(7):
        law.step(0.1, [1.0, 1.0], np.zeros(2), m, K_C)
    assert np.hypot(*(law.goal - [1.0, 1.0])) > 1.6


def test_arriving_ends_the_escape_and_a_covered_domain_has_no_goal():
    law = EscapeLaw(EscapeParams(stall_s=0.5, arrive_m=0.1))
    m = _map(covered_below_x=2.2)
    for _ in range(7):
        law.step(0.1, [2.0, 2.0], np.zeros(2), m, K_C)
    assert law.goal is not None
    grad = np.array([1.0, 2.0])
    assert np.array_equal(law.step(0.1, law.goal + [0.05, 0.0], grad, m, K_C), grad)
    assert law.goal is None
    full = _map(covered_below_x=10.0)
    law = EscapeLaw(EscapeParams(stall_s=0.5))
    for _ in range(8):
        assert np.array_equal(law.step(0.1, [2.0, 2.0], grad, full, K_C), grad)
    assert law.goal is None and law.escapes == 0


def test_the_safety_part_is_the_same_with_and_without_the_escape():
    params = ControllerParams()
    plain = CoverageController(0, params, GRID)
    esc = CoverageController(0, params, GRID, escape=EscapeLaw(EscapeParams(stall_s=0.2), sensing_radius_m=0.25))
    robots = {1: np.array([1.6, 1.0])}  # within R of robot 0: avoidance pushes
    obstacles = {"o1": np.array([1.0, 1.7])}
    for k in range(10):
        a = plain.step([1.0, 1.0, 0.3], 0.05, robots, obstacles)
        b = esc.step([1.0, 1.0, 0.3], 0.05, robots, obstacles)
        np.testing.assert_array_equal(plain.last.b_ap, esc.last.b_ap)
    assert esc.escape.goal is not None, "a robot standing still stalls"
    assert a != b, "the escape changed nothing"


@pytest.mark.parametrize("bad", [{"stall_s": 0}, {"covered_level": 1.5}, {"clearance_m": -1}])
def test_bad_parameters_are_refused_with_their_name(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        EscapeParams(**bad)
