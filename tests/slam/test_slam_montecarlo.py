"""The seeded study (Table I set-ups): reproducibility, shared random streams, and (slow) the ordering."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from testbed.slam import SlamArgumentError
from testbed.slam.simulation import SlamSetup, make_planner, paper_setup, run_episode


def test_runs_are_reproducible_and_planners_share_random_streams():
    setup = paper_setup(3, 12)
    a = run_episode(setup, make_planner(setup, "greedy"), seed=4, run=2)
    b = run_episode(setup, make_planner(setup, "greedy"), seed=4, run=2)
    np.testing.assert_array_equal(a.trace_per_state, b.trace_per_state)
    c = run_episode(setup, make_planner(setup, "circle"), seed=4, run=2)
    # Same layout and same start; different decisions, so different paths.
    np.testing.assert_array_equal(a.beacons_xy, c.beacons_xy)
    np.testing.assert_array_equal(a.true_poses[0], c.true_poses[0])
    assert not np.allclose(a.true_poses[-1], c.true_poses[-1])
    other = run_episode(setup, make_planner(setup, "greedy"), seed=4, run=3)
    assert not np.allclose(other.beacons_xy, a.beacons_xy)


def test_layouts_keep_clear_of_the_start_and_of_each_other():
    setup = paper_setup(7, 1)
    for run in range(10):
        b = run_episode(setup, make_planner(setup, "circle"), seed=0, run=run).beacons_xy
        assert b.shape == (7, 2) and np.all(np.abs(b) <= 5.0)
        assert np.all(np.hypot(*(b - setup.pose0[:2]).T) >= 2.5)
        d = np.hypot(*(b[:, None] - b[None]).transpose(2, 0, 1))
        assert np.all(d[np.triu_indices(7, 1)] >= 1.0)


def test_episode_records_planning_and_multistep_horizon_shrinks_at_the_end():
    setup = paper_setup(3, 6)
    res = run_episode(setup, make_planner(setup, "multistep", horizon_steps=3), seed=1, run=0)
    # Over the last two steps the horizon shrinks to 2 and 1: trees of 3 + 9 and 3 nodes.
    assert res.nodes_evaluated[-1] == 3 and res.nodes_evaluated[-2] == 12
    assert np.all(res.plan_time_s > 0.0) and res.trace_per_state.shape == (7,)
    assert set(np.round(res.controls_radps, 12)) <= set(np.round(setup.planning_model.turn_rates_radps, 12))


def test_setup_argument_errors():
    with pytest.raises(SlamArgumentError, match="paper_setup: n_beacons must be 3 or 7"):
        paper_setup(5, 50)
    with pytest.raises(SlamArgumentError, match=r"beacons_xy must be finite with shape \(2, 2\)"):
        SlamSetup(2, beacons_xy=((0.0, 1.0),))
    with pytest.raises(SlamArgumentError, match="name must be 'circle', 'greedy' or 'multistep'"):
        make_planner(paper_setup(3, 5), "random")


@pytest.mark.slow
def test_ordering_three_beacons_fifty_steps():
    # Table I's first cell on other seeds than the tool's: multi-step (N₀ = 8) below greedy in
    # the mean, and below the circle beyond two standard errors, on paired runs.
    setup = paper_setup(3, 50)
    final = {name: [] for name in ("circle", "greedy", "multistep")}
    for run in range(20):
        for name in final:
            planner = make_planner(setup, name, horizon_steps=8 if name == "multistep" else None)
            final[name].append(run_episode(setup, planner, seed=7, run=run).trace_per_state[-1])
    f = {k: np.array(v) for k, v in final.items()}
    d_greedy = f["multistep"] - f["greedy"]
    d_circle = f["multistep"] - f["circle"]
    assert d_greedy.mean() < 0.0
    assert d_circle.mean() < -2.0 * d_circle.std(ddof=1) / np.sqrt(d_circle.size)


@pytest.mark.slow
def test_nees_consistency_seven_beacons_greedy():
    setup = paper_setup(7, 50)
    runs = 40
    values = np.array([run_episode(setup, make_planner(setup, "greedy"), seed=3, run=r).nees for r in range(runs)])
    lo, hi = chi2.ppf([0.025, 0.975], runs * 17) / runs
    inside = (values.mean(0) >= lo) & (values.mean(0) <= hi)
    assert inside.mean() >= 0.8
