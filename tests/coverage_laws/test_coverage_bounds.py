"""Bounds on how fast the domain can be covered, held to the sensing function summed on a grid."""

import numpy as np
import pytest

from testbed.coverage.bounds import best_lanes, dose_bound_s, dose_rate, lane_dose
from testbed.coverage.grid import THESIS_GRID, Grid
from testbed.coverage.maps import footprint
from testbed.coverage.params import SensingParams

SENSING = SensingParams(12.0, 0.25)
FINE = Grid(201, 201, 0.0025)   # 0.5 m x 0.5 m at 2.5 mm


def test_dose_rate_is_the_footprint_integral():
    fp = footprint(FINE, (0.25, 0.25), SENSING)
    total = float(np.sum(fp.sensing * FINE.weights_m2[fp.window.index]))
    assert dose_rate(SENSING) == pytest.approx(total, rel=1e-3)


@pytest.mark.parametrize("offset", [0.0, 0.1, 0.2, 0.26])
def test_lane_dose_is_the_sensing_integrated_along_a_pass(offset):
    v, dt = 0.1, 0.001
    xs = np.arange(-0.3, 0.3, v * dt)
    node = np.array([0.0, offset])
    s = [float(np.clip(1 - ((x - node[0]) ** 2 + node[1] ** 2) / 0.0625, 0, None) ** 2 * 12.0) for x in xs]
    assert lane_dose(offset, v, SENSING) == pytest.approx(sum(s) * dt, rel=1e-3, abs=1e-9)


def test_lanes_meet_the_error_and_never_beat_the_dose_bound():
    bound = dose_bound_s(THESIS_GRID, 40.0, SENSING, 3, 0.001)
    lanes = best_lanes(THESIS_GRID, 40.0, SENSING, 3, 0.001)
    assert lanes.error < 0.001
    assert bound < lanes.time_s < 489.9    # the thesis's Experiment 4 time
    # more robots share the lanes
    assert best_lanes(THESIS_GRID, 40.0, SENSING, 6, 0.001).time_s == pytest.approx(lanes.time_s / 2)
