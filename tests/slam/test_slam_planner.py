"""Planners: exact search against brute force, zero-innovation prediction, the bound, Lemma 3."""

from __future__ import annotations

import math

import numpy as np
import pytest
from slam_helpers import SENSOR, mapped_estimate, model

import testbed.slam.planner as planner_module
from testbed.slam import (
    BeaconObservation,
    CirclePlanner,
    GreedyPlanner,
    MultiStepPlanner,
    Planner,
    PlanningModel,
    RangeBearingSensor,
    SlamArgumentError,
    SlamEstimate,
    add_beacon,
    brute_force_plan,
    final_trace_lower_bound,
    plan_sequence,
    predicted_estimate,
    zero_innovation_rollout,
)

LIMITED = RangeBearingSensor(0.5, np.deg2rad(1.0), max_range_m=5.0, fov_rad=math.radians(200.0))

CASES = {
    "3 controls, N=4, 3 beacons": (3, 4, 3, SENSOR, 21),
    "5 controls, N=3, 2 beacons": (5, 3, 2, SENSOR, 22),
    "3 controls, N=3, 4 beacons, range limit + field of view": (3, 3, 4, LIMITED, 23),
    "2 controls, N=6, 3 beacons": (2, 6, 3, SENSOR, 24),
}


@pytest.mark.parametrize("case", sorted(CASES), ids=sorted(CASES))
def test_search_matches_brute_force(case):
    n_controls, horizon, n_beacons, sensor, seed = CASES[case]
    est, _, _ = mapped_estimate(np.random.default_rng(seed), n_beacons=n_beacons, sensor=sensor)
    m = model(n_controls, sensor)
    ref = brute_force_plan(est, m, horizon)
    for use_bound in (True, False):
        got = plan_sequence(est, m, horizon, use_bound=use_bound)
        assert got.turn_rates_radps == ref.turn_rates_radps
        assert got.objective == pytest.approx(ref.objective, rel=1e-10)
    full_tree = sum(n_controls**d for d in range(1, horizon + 1))
    assert plan_sequence(est, m, horizon, use_bound=False).nodes_evaluated == full_tree
    assert full_tree < ref.nodes_evaluated  # prefix sharing: Σ|Γ|^d < N|Γ|^N


@pytest.mark.parametrize("big_batch", [False, True], ids=["solve path", "whitening path"])
def test_zero_innovation_prediction_equals_the_ekf_with_zero_innovations(big_batch, monkeypatch):
    # The planner's batched propagation (predict + update with the predicted-measurement
    # Jacobians at the predicted mean) against the EKF run on measurements equal to predictions.
    if big_batch:
        monkeypatch.setattr(planner_module, "_WHITEN_MIN_BATCH", 1)
    rng = np.random.default_rng(31)
    for sensor in (SENSOR, LIMITED):
        est, _, _ = mapped_estimate(rng, n_beacons=4, sensor=sensor)
        m = model(3, sensor)
        seq = rng.uniform(-0.3, 0.3, size=5)
        ours = predicted_estimate(est, m, seq)
        ekf = zero_innovation_rollout(est, m, seq)[-1]
        np.testing.assert_allclose(ours.mean, ekf.mean, atol=1e-12)
        np.testing.assert_allclose(ours.cov, ekf.cov, rtol=1e-8, atol=1e-13)
        # and it is not the prior: the prediction did something.
        assert not np.allclose(ours.cov, est.cov)


def test_plan_objective_is_what_the_ekf_then_produces():
    est, _, _ = mapped_estimate(np.random.default_rng(32))
    m = model(3)
    plan = plan_sequence(est, m, 5)
    final = zero_innovation_rollout(est, m, plan.turn_rates_radps)[-1]
    assert plan.objective == pytest.approx(final.trace_per_state, rel=1e-9)


@pytest.mark.parametrize("sensor", [SENSOR, LIMITED], ids=["all around", "range limit + fov"])
def test_lower_bound_holds_for_every_completion(sensor):
    rng = np.random.default_rng(41)
    m = model(3, sensor)
    ratios = []
    for trial in range(4):
        est, _, _ = mapped_estimate(rng, n_beacons=3, steps=int(rng.integers(2, 20)), sensor=sensor)
        for s in (1, 2, 3):
            lb = final_trace_lower_bound(est, m, s)
            finals = [
                np.trace(zero_innovation_rollout(est, m, [m.turn_rates_radps[j] for j in idx])[-1].cov)
                for idx in np.ndindex(*([3] * s))
            ]
            # Any turn rates inside [min Γ, max Γ], not only Γ's.
            finals += [
                np.trace(zero_innovation_rollout(est, m, rng.uniform(-0.3, 0.3, size=s))[-1].cov) for _ in range(5)
            ]
            assert lb <= min(finals) * (1 + 1e-12), (trial, s, lb, min(finals))
            ratios.append(lb / min(finals))
    if sensor is SENSOR:
        # Not a trivial bound either: with every beacon in view it is within 15 % over 1–3 steps
        # (measured 0.86–0.98). With a range limit it still assumes every beacon seen, so looser.
        assert min(ratios) > 0.8


def test_lower_bound_holds_when_the_robot_could_reach_a_beacon():
    # A beacon 1.2 m ahead: within reach in three steps of 0.5 m, so its information is unbounded.
    rng = np.random.default_rng(43)
    est = SlamEstimate.initial([0.0, 0.0, 0.0], np.diag([1e-3, 1e-3, 1e-4]))
    for i, z in enumerate([(1.2, 0.1), (4.0, 1.5), (3.0, -2.0)]):
        est = add_beacon(est, SENSOR, BeaconObservation(i, *z))
    m = model(3)
    for s in (2, 3, 4):
        lb = final_trace_lower_bound(est, m, s)
        finals = [
            np.trace(zero_innovation_rollout(est, m, [m.turn_rates_radps[j] for j in idx])[-1].cov)
            for idx in np.ndindex(*([3] * s))
        ]
        finals += [np.trace(zero_innovation_rollout(est, m, rng.uniform(-0.3, 0.3, s))[-1].cov) for _ in range(5)]
        assert 0.0 < lb <= min(finals)


def test_branch_and_bound_prunes_and_stays_exact():
    est, _, _ = mapped_estimate(np.random.default_rng(20), n_beacons=3, steps=20)
    m = model(3)
    with_bound = plan_sequence(est, m, 7, use_bound=True)
    without = plan_sequence(est, m, 7, use_bound=False)
    assert with_bound.turn_rates_radps == without.turn_rates_radps
    assert with_bound.objective == without.objective
    assert with_bound.subtrees_pruned > 0
    assert with_bound.nodes_evaluated < without.nodes_evaluated


def closed_loop_zero_innovation(est, m, planner, steps):
    """Apply the planner for ``steps`` steps with zero innovations (Assumptions II, III)."""
    applied = []
    for k in range(steps):
        g = planner.next_control(est, steps - k)
        applied.append(g)
        est = zero_innovation_rollout(est, m, [g])[-1]
    return est, tuple(applied)


def test_lemma_3_mpc_equals_n_step_optimum_and_beats_greedy():
    # Under Assumptions II and III: tr(P_N^mpc) = tr(P_N^N-step) <= tr(P_N^greedy) (paper, Lemma 3).
    m = model(3)
    strict = 0
    rng = np.random.default_rng(51)
    for trial in range(6):
        est, _, _ = mapped_estimate(rng, n_beacons=3, steps=int(rng.integers(3, 12)))
        N = 6
        nstep = plan_sequence(est, m, N)
        mpc_final, mpc_seq = closed_loop_zero_innovation(est, m, MultiStepPlanner(m), N)
        greedy_final, _ = closed_loop_zero_innovation(est, m, GreedyPlanner(m), N)
        assert mpc_final.trace_per_state == pytest.approx(nstep.objective, rel=1e-9)
        assert mpc_seq == nstep.turn_rates_radps  # Bellman: re-planning keeps the tail
        assert mpc_final.trace_per_state <= greedy_final.trace_per_state * (1 + 1e-12)
        strict += mpc_final.trace_per_state < greedy_final.trace_per_state * (1 - 1e-6)
        circle_final, _ = closed_loop_zero_innovation(est, m, CirclePlanner(m.turn_rates_radps[0]), N)
        assert mpc_final.trace_per_state <= circle_final.trace_per_state
    assert strict >= 1  # the look-ahead does matter on some of these


def test_planners_share_one_interface_and_horizons_shrink():
    est, _, _ = mapped_estimate(np.random.default_rng(61))
    m = model(3)
    planners = [CirclePlanner(0.1), GreedyPlanner(m), MultiStepPlanner(m, horizon_steps=3), MultiStepPlanner(m)]
    for p in planners:
        assert isinstance(p, Planner)
        g = p.next_control(est, 2)
        assert isinstance(g, float)
        assert g == 0.1 or g in m.turn_rates_radps
    receding = planners[2]
    assert [receding.horizon(k) for k in (10, 4, 3, 2, 1)] == [3, 3, 3, 2, 1]
    assert receding.plan(est, 2).horizon_steps == 2
    assert planners[3].plan(est, 4).horizon_steps == 4
    # Greedy is the one-step search: the child with the smallest next trace.
    nexts = [zero_innovation_rollout(est, m, [g])[-1].trace_per_state for g in m.turn_rates_radps]
    assert planners[1].next_control(est, 5) == m.turn_rates_radps[int(np.argmin(nexts))]


def test_planner_argument_errors():
    m = model(3)
    est, _, _ = mapped_estimate(np.random.default_rng(62))
    with pytest.raises(SlamArgumentError, match="horizon 20 with 3 controls is 3486784401 sequences"):
        MultiStepPlanner(m).plan(est, 20)
    with pytest.raises(SlamArgumentError, match="turn_rates_radps must be a non-empty set of distinct values"):
        PlanningModel(m.motion, m.sensor, 0.5, (0.1, 0.1))
    with pytest.raises(SlamArgumentError, match="speed_mps must be >= 0, got -1.0"):
        PlanningModel(m.motion, m.sensor, -1.0, (0.1,))
    with pytest.raises(SlamArgumentError, match="horizon_steps must be an int >= 1, got 0"):
        plan_sequence(est, m, 0)
    with pytest.raises(SlamArgumentError, match="steps_left must be an int >= 1, got 0"):
        GreedyPlanner(m).plan(est, 0)
