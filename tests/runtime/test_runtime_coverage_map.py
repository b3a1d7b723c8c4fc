"""The agent's COVERAGE_MAP: its controller's own map, quantised, and thinned when too big for a datagram."""

import numpy as np

from testbed.control.idle import Idle
from testbed.coverage.grid import Grid
from testbed.coverage.maps import CoverageMap
from runtime_helpers import idle_controller, thesis_estimator
from testbed.mocap.frames import MocapTransform
from testbed.protocol import MAX_MAP_CELLS, decode
from testbed.runtime.agent_core import AgentCore


class _MapKeeper(Idle):
    def __init__(self, cmap):
        self.cmap = cmap

    def coverage_map(self):
        return self.cmap


def _core(controller):
    return AgentCore(2, thesis_estimator(), controller, MocapTransform())


def test_no_map_no_message():
    assert _core(idle_controller()).coverage_map_msg(0, 0.0) is None


def test_thesis_grid_goes_whole_and_quantised():
    grid = Grid(n_rows=160, n_cols=160, spacing_m=5 / 160)
    values = np.random.default_rng(1).uniform(0, 40.0, grid.shape)
    msg = decode(_core(_MapKeeper(CoverageMap(grid, 40.0, values))).coverage_map_msg(7, 0.07).encode())
    assert (msg.robot_index, msg.rows, msg.cols, msg.tick, msg.full_scale) == (2, 160, 160, 7, 40.0)
    back = msg.levels() / 255.0 * msg.full_scale
    assert np.abs(back - values).max() <= 0.5 * 40.0 / 255 + 1e-9


def test_large_grid_is_thinned_to_fit_one_datagram():
    grid = Grid(n_rows=300, n_cols=400, spacing_m=0.01)
    values = np.zeros(grid.shape)
    values[:, 200:] = 40.0
    msg = _core(_MapKeeper(CoverageMap(grid, 40.0, values))).coverage_map_msg(0, 0.0)
    assert msg.rows * msg.cols <= MAX_MAP_CELLS and msg.rows >= 100 and msg.cols >= 130
    lv = msg.levels()
    assert (lv[:, : lv.shape[1] // 2 - 1] == 0).all() and (lv[:, lv.shape[1] // 2 + 1:] == 255).all()
    assert len(msg.encode()) <= 65507
