"""The nodes a robot can sense while it keeps out of the obstacles' safety discs, and the error
floor they make (the thesis set-ups 1-3 cannot reach e < 0.001)."""

import math

import numpy as np
import pytest

from testbed.coverage.grid import THESIS_GRID, Grid
from testbed.coverage.maps import coverage_error
from testbed.coverage.monitor import CoverageMonitor
from testbed.coverage.params import SensingParams
from testbed.coverage.reachable import error_floor, reachable_nodes

THESIS_OBSTACLES = [(1.9, 2.2), (3.1, 4.3)]


def _distance_to(grid, xy):
    x, y = np.meshgrid(grid.x_m, grid.y_m)
    return np.hypot(x - xy[0], y - xy[1])


def test_one_obstacle_hides_the_disc_of_radius_r_minus_sensing():
    reach = reachable_nodes(THESIS_GRID, [(2.5, 2.5)], 0.5, 0.25)
    rho = _distance_to(THESIS_GRID, (2.5, 2.5))
    assert not reach[rho < 0.249].any()
    assert reach[rho > 0.251].all()


def test_overlapping_keep_outs_hide_more_than_each_alone():
    # Two discs of r = 0.5 whose centres are 0.6 m apart: the node midway is 0.3 m from both
    # (alone, either would let a robot stand 0.5 m out along the line away from it), yet every
    # position within 0.25 m of it is inside one disc or the other.
    obstacles = [(2.2, 2.5), (2.8, 2.5)]
    reach = reachable_nodes(THESIS_GRID, obstacles, 0.5, 0.25)
    i, j = round(2.5 / THESIS_GRID.spacing_m), round(2.5 / THESIS_GRID.spacing_m)
    assert not reach[i, j]
    alone = reachable_nodes(THESIS_GRID, obstacles[:1], 0.5, 0.25) & reachable_nodes(THESIS_GRID, obstacles[1:], 0.5, 0.25)
    assert (~reach).sum() > (~alone).sum()


def test_thesis_floor_is_above_the_satisfactory_error():
    reach = reachable_nodes(THESIS_GRID, THESIS_OBSTACLES, 0.5, 0.25)
    floor = error_floor(THESIS_GRID, reach)
    # about two discs of radius 0.25 m over the 24.69 m^2 the nodes span
    assert floor == pytest.approx(2 * math.pi * 0.25 ** 2 / 24.6884765625, rel=0.03)
    assert floor > 0.001
    # the floor is the error of the best map the obstacles allow
    best = np.where(reach, 40.0, 0.0)
    assert coverage_error(best, THESIS_GRID, 40.0) == pytest.approx(floor)
    # a robot sensing the whole domain (thesis Experiment 4) leaves no floor
    assert reachable_nodes(THESIS_GRID, THESIS_OBSTACLES, 0.5, 7.0710678).all()
    assert reachable_nodes(THESIS_GRID, [], 0.5, 0.25).all()


def test_bad_radii_are_refused():
    with pytest.raises(ValueError, match="sensing_radius_m > 0"):
        reachable_nodes(THESIS_GRID, THESIS_OBSTACLES, 0.5, 0.0)


def test_monitor_reports_floor_and_reachable_error():
    grid = Grid(40, 40, 0.125)
    mon = CoverageMonitor(grid, 40.0, ["a"], [SensingParams(12.0, 0.25)], {"o": (2.5, 2.5)}, 0.5, 1.0, 3.0, 0.001)
    mon.add(0.0, np.array([[1.0, 1.0]]), 0.0)
    s = mon.summary()
    assert 0 < s["error_floor"] < 0.02 and s["reachable_fraction"] == pytest.approx(1 - s["error_floor"])
    # the reachable error leaves out the hidden nodes, so it is below the whole domain's
    reach = mon.reachable
    q = np.where(reach, 20.0, 0.0)
    mon.load_map(q)
    mon.add(0.1, np.array([[1.0, 1.0]]), 0.0)
    s = mon.summary()
    assert s["final_reachable_error"] == pytest.approx(0.125)           # (1/2)^3 on every reachable node
    assert s["final_coverage_error"] > s["final_reachable_error"]
    assert s["time_to_satisfactory_reachable_s"] is None


def test_with_the_arena_normaliser_the_reachable_error_stays_grid_normalised():
    grid = Grid(40, 40, 0.125)
    mon = CoverageMonitor(grid, 40.0, ["a"], [SensingParams(12.0, 0.25)], {}, 0.5, 1.0, 3.0, 0.001,
                          error_area_m2=25.0)
    mon.load_map(np.full(grid.shape, 20.0))
    e, _, _ = mon.add(0.0, np.array([[1.0, 1.0]]), 0.0)
    s = mon.summary()
    assert s["error_floor"] == 0.0 and s["final_reachable_error"] == pytest.approx(0.125)
    assert e == pytest.approx(0.125 * float(grid.weights_m2.sum()) / 25.0)
