"""The controller object: map bookkeeping, merging in proximity, and the command it returns."""

import math

import numpy as np
import pytest

from testbed.coverage import (
    THESIS_GRID,
    THESIS_OBSTACLES_M,
    ControllerParams,
    CoverageController,
    CoverageMap,
    PairParams,
    ProximityParams,
    SensingParams,
    avoidance_proximity,
    coverage_gradient_full,
    sensing_full,
    unicycle_command,
    update_full,
)


def test_thesis_defaults():
    p = ControllerParams()
    assert (p.robot_pair.avoidance.detection_radius_m, p.robot_pair.avoidance.safety_radius_m) == (1.0, 0.5)
    assert (p.obstacle.detection_radius_m, p.obstacle.safety_radius_m, p.obstacle.inner_factor) == (1.0, 0.5, 0.2)
    assert (p.robot_pair.avoidance.gamma, p.robot_pair.proximity.gamma) == (0.025, 0.075)
    assert p.robot_pair.proximity.radius_m == 3.0
    assert (p.sensing.peak, p.sensing.radius_m, p.c_star, p.delta) == (12.0, 0.25, 40.0, 2.0)
    assert (p.gains.k_hat, p.gains.k_c, p.gains.k_omega) == (1.25, 1.5e-4, 1.0)
    assert THESIS_OBSTACLES_M == ((1.9, 2.2), (3.1, 4.3))


def test_step_integrates_own_map_and_returns_the_law():
    rng = np.random.default_rng(1)
    ctl = CoverageController("r1")
    params = ctl.params
    q_ref = np.zeros(THESIS_GRID.shape)
    s_prev = np.zeros(THESIS_GRID.shape)
    pose = np.array([1.0, 1.0, 0.2])
    obstacles = dict(zip(("o1", "o2"), THESIS_OBSTACLES_M))
    for _ in range(20):
        pose = pose + np.array([*rng.normal(0, 0.03, 2), rng.normal(0, 0.1)])
        robots = {"r2": pose[:2] + rng.uniform(-1.2, 1.2, 2), "r3": np.array([4.0, 4.0])}
        cmd = ctl.step(pose, 0.25, robots, obstacles)
        s_now = sensing_full(THESIS_GRID, pose[:2], params.sensing)
        q_ref = update_full(q_ref, s_prev, s_now, 0.25, params.c_star)
        s_prev = s_now
        np.testing.assert_allclose(ctl.map.values, q_ref, rtol=1e-12, atol=1e-12)
        v, b_ap = avoidance_proximity(pose[:2], robots, obstacles, params)
        b_c = coverage_gradient_full(q_ref, THESIS_GRID, pose[:2], params.sensing, params.c_star)
        np.testing.assert_allclose(ctl.last.b_ap, b_ap)
        np.testing.assert_allclose(ctl.last.b_c, b_c, rtol=1e-9, atol=1e-9)
        expected = unicycle_command(pose[2], b_ap, b_c, params.gains)
        assert cmd.speed_mps == pytest.approx(expected.speed_mps, rel=1e-9, abs=1e-12)
        assert cmd.yaw_rate_radps == pytest.approx(expected.yaw_rate_radps, rel=1e-9, abs=1e-12)
        assert ctl.last.objective == pytest.approx(v)


def test_merges_only_peers_within_proximity():
    params = ControllerParams(robot_pairs={"far": PairParams(proximity=ProximityParams(radius_m=0.5))})
    ctl = CoverageController("me", params)
    rng = np.random.default_rng(2)
    near_map = CoverageMap(THESIS_GRID, 40.0, rng.uniform(0, 40, THESIS_GRID.shape))
    far_map = CoverageMap(THESIS_GRID, 40.0, rng.uniform(0, 40, THESIS_GRID.shape))
    near_before, far_before = near_map.values.copy(), far_map.values.copy()
    robots = {"near": (3.0, 2.0), "far": (2.0, 2.6)}     # near: 1.0 m < 3.0; far: 0.6 m > 0.5
    ctl.step((2.0, 2.0, 0.0), 0.1, robots, {}, {"near": near_map, "far": far_map})
    assert ctl.last.merged == ("near",)
    own = update_full(np.zeros(THESIS_GRID.shape), 0, sensing_full(THESIS_GRID, (2.0, 2.0), params.sensing),
                      0.1, 40.0)
    np.testing.assert_allclose(ctl.map.values, np.maximum(own, near_before), rtol=1e-12)
    np.testing.assert_array_equal(near_map.values, near_before)
    np.testing.assert_array_equal(far_map.values, far_before)


def test_alone_on_an_empty_map_the_robot_turns_to_nothing_in_particular():
    # Alone, on an empty map and far from obstacles, a_i is symmetric: no push at all.
    ctl = CoverageController(0, ControllerParams(sensing=SensingParams(radius_m=0.25)))
    cmd = ctl.step((2.0, 2.0, 0.7), 0.0)
    assert np.allclose(ctl.last.b_c, 0.0, atol=1e-9)
    assert abs(cmd.speed_mps) < 1e-9


def test_leaves_the_grid_without_failing():
    ctl = CoverageController(0)
    for x in (4.9, 5.3, 6.0, 8.0):
        cmd = ctl.step((x, 2.0, 0.0), 0.2)
        assert math.isfinite(cmd.speed_mps) and math.isfinite(cmd.yaw_rate_radps)
    assert np.all(ctl.last.b_c == 0.0)
    assert ctl.map.values.max() > 0


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda c: c.step((1.0, 1.0), 0.1), r"pose must be a finite \(x, y, theta\)"),
        (lambda c: c.step((1.0, 1.0, 0.0), 0.1, {"me": (2.0, 2.0)}), "not this one"),
        (lambda c: c.step((1.0, 1.0, 0.0), 0.1, {}, {}, {"x": CoverageMap(THESIS_GRID, 40.0)}),
         r"peer_maps\['x'\] given without its position"),
        (lambda c: c.step((1.0, 1.0, 0.0), float("inf")), "dt_s must be a finite number >= 0"),
        (lambda c: CoverageController("me", params="defaults"), "params must be ControllerParams"),
        (lambda c: CoverageController("me", preference=np.ones((2, 2))), "preference must be a"),
    ],
)
def test_bad_arguments(call, message):
    ctl = CoverageController("me")
    with pytest.raises(ValueError, match=message):
        call(ctl)
