"""The exact single-sensor optimum (Z §IV) against brute force, and its special cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tracking_helpers import KINDS, brute_force, random_geometry, random_prior_info, weights_for
from testbed.tracking import SensorModel, next_sensing_location, solve_single_sensor
from testbed.tracking.geometry import FeasibleCase, facing_boundary, is_feasible, step_radius
from testbed.tracking.objective import posterior_trace

CASES = (FeasibleCase.I, FeasibleCase.II, FeasibleCase.III)


def test_matches_dense_brute_force_in_every_case_and_sensor_type(rng):
    seen = {}
    worst = 0.0
    for case in CASES:
        for kind in KINDS:
            for isotropic in (False, True):
                for _ in range(12):
                    A = random_prior_info(rng, isotropic)
                    a, b = weights_for(kind, rng)
                    c, r, rho = random_geometry(case, rng)
                    sol = solve_single_sensor(A, c, r, rho, a, b)
                    seen[(sol.case, kind, isotropic)] = seen.get((sol.case, kind, isotropic), 0) + 1
                    assert is_feasible(sol.s, c, r, rho, tol_m=1e-9)
                    f_true = posterior_trace(np.linalg.inv(A), sol.s[None], [[a, b]])
                    assert sol.objective == pytest.approx(f_true, rel=1e-9)
                    f_bf, _, f_int = brute_force(A, a, b, c, r, rho)
                    # Never beaten by any sampled point, interior points included (Lemma 3).
                    assert sol.objective <= f_bf * (1.0 + 1e-8)
                    assert sol.objective <= f_int * (1.0 + 1e-12)
                    worst = max(worst, (sol.objective - f_bf) / f_bf)
    # Coverage really happened: every case × sensor type × (λ₁ ≠ λ₂, λ₁ = λ₂).
    for case in CASES:
        for kind in KINDS:
            for iso in (False, True):
                assert seen.get((case, kind, iso), 0) == 12, (case, kind, iso)
    assert worst <= 1e-8


def test_brute_force_is_fine_enough_to_catch_a_wrong_answer(rng):
    # The comparison above can fail: a feasible but non-optimal point is caught by the grid.
    A = random_prior_info(rng)
    c, r, rho = random_geometry(FeasibleCase.I, rng)
    sol = solve_single_sensor(A, c, r, rho, 0.25, 2.0)
    wrong = c + r * (c / np.linalg.norm(c))  # straight away from the target: feasible, poor
    f_wrong = posterior_trace(np.linalg.inv(A), wrong[None], [[0.25, 2.0]])
    f_bf, _, _ = brute_force(A, 0.25, 2.0, c, r, rho)
    assert f_wrong > f_bf * (1.0 + 1e-6)
    assert sol.objective < f_wrong


def test_case_iv_moves_straight_away_by_r():
    c = np.array([0.6, -0.8])
    r, rho = 0.5, 2.0
    sol = solve_single_sensor(np.eye(2), c, r, rho, 0.25, 2.0)
    assert sol.case is FeasibleCase.IV
    np.testing.assert_allclose(sol.s, c * (1.0 + r / 1.0), atol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_equal_eigenvalues_in_case_i_go_to_d(kind, rng):
    # λ₁ = λ₂ (App. H): D = ĉ(‖c‖ − r) is optimal (or, distance-only, a tie broken towards it).
    for _ in range(10):
        a, b = weights_for(kind, rng)
        c, r, rho = random_geometry(FeasibleCase.I, rng)
        sol = solve_single_sensor(rng.uniform(0.1, 2.0) * np.eye(2), c, r, rho, a, b)
        n = np.linalg.norm(c)
        np.testing.assert_allclose(sol.s, c / n * (n - r), atol=1e-7)


@pytest.mark.parametrize("kind", KINDS)
def test_equal_eigenvalues_in_case_ii_go_to_g(kind, rng):
    # f is constant on the arc E-G-F (App. J): the paper picks G = ρĉ, nearest to C.
    for _ in range(10):
        a, b = weights_for(kind, rng)
        c, r, rho = random_geometry(FeasibleCase.II, rng)
        sol = solve_single_sensor(rng.uniform(0.1, 2.0) * np.eye(2), c, r, rho, a, b)
        np.testing.assert_allclose(sol.s, rho * c / np.linalg.norm(c), atol=1e-7)


def test_tie_rho_equals_sigma_ratio_in_case_ii_goes_to_g(rng):
    # κ_d = κ_θ = 1 and ρ = σ_d/σ_θ: f constant on C_ρ whatever the prior (App. J).
    hits = 0
    for _ in range(20):
        c, r, rho = random_geometry(FeasibleCase.II, rng)
        a = rng.uniform(0.2, 2.0)
        b = a * rho * rho  # a ρ² = b  <=>  ρ = σ_d/σ_θ
        A = random_prior_info(rng)
        sol = solve_single_sensor(A, c, r, rho, a, b)
        f_bf, _, _ = brute_force(A, a, b, c, r, rho)
        assert sol.objective <= f_bf * (1.0 + 1e-8)
        np.testing.assert_allclose(sol.s, rho * c / np.linalg.norm(c), atol=1e-7)
        hits += 1
    assert hits == 20


def test_distance_only_objective_depends_on_direction_only(rng):
    # Why ties are broken towards the target: a distance sensor gains nothing by being far.
    A = random_prior_info(rng)
    s = np.array([[1.0, 2.0], [3.0, 6.0]])
    f = [posterior_trace(np.linalg.inv(A), p[None], [[0.5, 0.0]]) for p in s]
    assert f[0] == pytest.approx(f[1], rel=1e-12)


def test_invisible_sensor_closes_in_within_constraints():
    sensor = SensorModel.distance_bearing(1.0, 0.1)
    target = np.array([1.0, 1.0])
    # Case I: to D, a full step towards the target.
    p = next_sensing_location(np.eye(2), [11.0, 1.0], target, 1.5, 2.0, sensor, visible=False)
    np.testing.assert_allclose(p, [9.5, 1.0], atol=1e-12)
    # Keep-out active: stop at ρ.
    p = next_sensing_location(np.eye(2), [4.0, 1.0], target, 1.5, 2.0, sensor, visible=False)
    np.testing.assert_allclose(p, [3.0, 1.0], atol=1e-12)


def test_global_frame_wrapper_is_the_relative_solution_translated(rng):
    sensor = SensorModel.distance_bearing(2.0, 0.7)
    P = np.linalg.inv(random_prior_info(rng))
    target = np.array([5.0, -3.0])
    pos = target + np.array([4.0, 1.5])
    p = next_sensing_location(P, pos, target, 1.2, 2.0, sensor)
    a, b = sensor.info_weights
    rel = solve_single_sensor(np.linalg.inv(P), pos - target, 1.2, 2.0, a, b).s
    np.testing.assert_allclose(p, target + rel, atol=1e-12)
    # r = min(v_max δt, ‖c‖): a huge step is capped at the distance to the target.
    p = next_sensing_location(P, pos, target, 100.0, 2.0, sensor)
    assert np.linalg.norm(p - pos) <= np.linalg.norm(pos - target) + 1e-12


def test_optimum_lies_on_the_target_facing_boundary(rng):
    for case in CASES:
        for _ in range(10):
            A = random_prior_info(rng)
            c, r, rho = random_geometry(case, rng)
            sol = solve_single_sensor(A, c, r, rho, 0.25, 2.0)
            arcs = facing_boundary(c, r, rho)
            d = min(
                np.min(np.linalg.norm(arc.point(np.linspace(0, 1, 20001)) - sol.s, axis=1))
                for arc in arcs
            )
            assert d < 1e-3 * max(r, rho)


def test_step_radius_caps_at_distance():
    assert step_radius(3.0, 1.2) == 1.2
    assert step_radius(0.5, 1.2) == 0.5
    assert math.isclose(step_radius(0.0, 1.2), 0.0)
