"""The coverage control law of the coverage plug-in: peer maps from known poses, merging within proximity."""

import numpy as np
import pytest

from testbed.control.base import Pose
from testbed.control.coverage import CoverageAgentController
from testbed.coverage.grid import Grid


def make(index=0, **params):
    ctx = {"self_index": index, "sensing": {0: (12.0, 0.25), 1: (12.0, 0.25)}, "obstacles": {"o": (4.0, 4.0)},
           "grid": Grid(), "c_star": 40.0}
    return CoverageAgentController(params, ctx)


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
    assert near.coverage_map().values[peer_cell] > 0
    assert far.coverage_map().values[peer_cell] == 0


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


def make_ids(**params):
    ctx = {"self_index": 0, "robot_ids": ["a", "b", "c"], "sensing": {i: (12.0, 0.25) for i in range(3)},
           "obstacles": {"o": (4.0, 4.0)}, "grid": Grid(), "c_star": 40.0}
    return CoverageAgentController(params, ctx)


def test_per_pair_parameters_by_scenario_id():
    c = make_ids(pairs={"b": {"proximity": False, "R_m": 1.5, "r_m": 0.6}},
                 obstacle_pairs={"o": {"avoid": False}})
    p = c.core.params
    assert not p.pair(1).proximity.enabled and p.pair(1).avoidance.detection_radius_m == 1.5
    assert p.pair(1).avoidance.safety_radius_m == 0.6 and p.pair(1).avoidance.gamma == 0.025
    assert p.pair(2).proximity.enabled and p.pair(2).avoidance.detection_radius_m == 1.0  # the default
    assert not p.obstacle_pair("o").enabled
    # Far from b (beyond R-hat) with its proximity off, nothing pulls the robot towards it;
    # with c in the same place, proximity does.
    far = {1: Pose(4.5, 1.0, 0.0)}
    assert c.compute(0.0, Pose(0.5, 1.0, 0.0), far).v_mps == pytest.approx(0.0, abs=1e-6)
    c2 = make_ids()
    assert c2.compute(0.0, Pose(0.5, 1.0, 0.0), far).v_mps > 0.01
    with pytest.raises(ValueError, match="no robot 'z'"):
        make_ids(pairs={"z": {"proximity": False}})
    with pytest.raises(ValueError, match=r"pairs\['b'\]: unknown parameter"):
        make_ids(pairs={"b": {"k_c": 1.0}})


def test_preference_map_from_regions():
    c = make_ids(preference={"default": 0.0, "regions": [{"rect": [0.0, 2.5, 0.0, 5.0], "weight": 2.0}]})
    phi = c.core.preference
    grid = Grid()
    assert phi[0, 0] == 2.0 and phi[0, -1] == 0.0 and phi.shape == grid.shape
    # On an empty map the coverage gradient pulls only towards the preferred (left) half.
    cmd = c.compute(0.0, Pose(2.55, 2.5, np.pi), {})
    assert cmd.v_mps > 0  # facing -x, towards the preferred half
    with pytest.raises(ValueError, match="not all 0"):
        make_ids(preference={"default": 0.0})


def test_thesis_dsp_options_reach_the_controller():
    from testbed.coverage.params import HeadingMode, MapSharing
    c = make(heading="thesis_dsp", map_sharing="dsp_chain")
    assert c.core.params.gains.heading_mode is HeadingMode.THESIS_DSP
    assert c.core.params.map_sharing is MapSharing.DSP_CHAIN
    assert make().core.params.map_sharing is MapSharing.BEFORE_GRADIENT
    # Chain sharing also merges this robot's map into its copy of the peer's (both ways).
    for k in range(20):
        c.compute(k * 0.01, Pose(1.0, 1.0, 0.0), {1: Pose(2.0, 1.0, 0.0)})
    own_cell = (int(round(1.0 / Grid().spacing_m)), int(round(1.0 / Grid().spacing_m)))
    assert c.peer_maps[1].values[own_cell] > 0
    with pytest.raises(ValueError, match="map_sharing"):
        make(map_sharing="gossip")
