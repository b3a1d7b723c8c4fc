"""The coverage controller plug-in: peer maps from known poses, merging within proximity."""

import numpy as np
import pytest

from testbed.control.base import Pose
from testbed.control.registry import create
from testbed.coverage.grid import Grid


def make(index=0, **params):
    ctx = {"self_index": index, "sensing": {0: (12.0, 0.25), 1: (12.0, 0.25)}, "obstacles": {"o": (4.0, 4.0)},
           "grid": Grid(), "c_star": 40.0}
    return create("coverage", {**params, "context": ctx}, np.random.default_rng(0))


def test_peer_map_is_built_from_its_poses_and_merged_in_proximity():
    near, far = make(R_hat_m=3.0), make(R_hat_m=0.5)
    for k in range(50):
        t = k * 0.01
        for c in (near, far):
            c.compute(t, Pose(1.0, 1.0, 0.0), {1: Pose(2.0, 1.0 + 0.01 * k, 0.0)})
    # Both kept a map of the peer's sensing...
    assert near.peer_maps[1].values.sum() > 0 and far.peer_maps[1].values.sum() > 0
    np.testing.assert_allclose(near.peer_maps[1].values, far.peer_maps[1].values)
    # ... but only the one with the peer inside R-hat merged it into its own.
    grid = Grid()
    peer_cell = (int(round(1.25 / grid.spacing_m)), int(round(2.0 / grid.spacing_m)))
    assert near.own_map.values[peer_cell] > 0
    assert far.own_map.values[peer_cell] == 0


def test_commands_are_finite_and_avoidance_pushes_away_from_a_close_peer():
    c = make(k_c=1e-12)  # coverage off in effect: only avoidance acts
    c.compute(0.0, Pose(1.0, 1.0, 0.0), {1: Pose(1.6, 1.0, 0.0)})
    cmd = c.compute(0.01, Pose(1.0, 1.0, 0.0), {1: Pose(1.6, 1.0, 0.0)})
    # The peer is straight ahead inside R: the robot backs off (negative speed along its heading).
    assert np.isfinite(cmd.v_mps) and cmd.v_mps < 0


def test_bad_parameters_are_rejected():
    with pytest.raises(ValueError, match="unknown parameter"):
        make(kc=1.0)
    with pytest.raises(ValueError, match="heading must be"):
        make(heading="sideways")
