"""Gauss–Seidel relaxation (Algorithm 1) against its start and against exhaustive search."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_helpers import random_prior_info
from testbed.tracking import gauss_seidel, solve_single_sensor
from testbed.tracking.geometry import (
    boundary_grid,
    facing_boundary,
    is_feasible,
    step_radius,
)
from testbed.tracking.objective import posterior_trace, trace_of_inverse

WEIGHTS = ([0.25, 2.0], [0.0, 4.0], [0.5, 0.0])  # d+b, bearing-only, distance-only


def _team(rng, m, spread=3.0):
    """Sensors 2–8 m from the target, various cases, staying feasible (‖c‖ ≥ ρ)."""
    c = []
    for _ in range(m):
        n = rng.uniform(2.5, 8.0)
        phi = rng.uniform(-np.pi, np.pi)
        c.append(n * np.array([np.cos(phi), np.sin(phi)]))
    c = np.array(c)
    rho = rng.uniform(0.5, 2.4, size=m)
    r = np.array([step_radius(np.linalg.norm(ci), rng.uniform(0.3, spread)) for ci in c])
    w = np.array([WEIGHTS[k] for k in rng.integers(0, 3, size=m)])
    return c, r, rho, w


def test_never_worse_than_staying_and_monotone(rng):
    for _ in range(30):
        m = int(rng.integers(2, 7))
        c, r, rho, w = _team(rng, m)
        A = random_prior_info(rng)
        res = gauss_seidel(A, c, r, rho, w)
        start = posterior_trace(np.linalg.inv(A), c, w)
        assert res.history[0] == pytest.approx(start, rel=1e-12)
        assert res.objective <= start * (1 + 1e-12)
        # Each exact coordinate step can only lower the objective.
        assert all(b <= a * (1 + 1e-12) for a, b in zip(res.history, res.history[1:]))
        assert 1 <= res.sweeps <= 4
        for i in range(m):
            assert is_feasible(res.s[i], c[i], r[i], rho[i], tol_m=1e-9)
        assert res.objective == pytest.approx(posterior_trace(np.linalg.inv(A), res.s, w), rel=1e-10)


def _info(pts, a, b):
    w = np.einsum("ni,ni->n", pts, pts)
    js = np.stack([-pts[:, 1], pts[:, 0]], axis=1)
    return (a / w)[:, None, None] * np.einsum("ni,nj->nij", pts, pts) + (b / w**2)[
        :, None, None
    ] * np.einsum("ni,nj->nij", js, js)


def test_close_to_exhaustive_search_on_two_sensors(rng):
    gaps = []
    for _ in range(25):
        c, r, rho, w = _team(rng, 2)
        A = random_prior_info(rng)
        res = gauss_seidel(A, c, r, rho, w)
        # Exhaustive over fine grids of both boundaries (240 arcs each: 58 081 pairs).
        g0, g1 = (boundary_grid(facing_boundary(c[i], r[i], rho[i]), 240) for i in range(2))
        total = A + _info(g0, *w[0])[:, None] + _info(g1, *w[1])[None, :]
        best = float(trace_of_inverse(total).min())
        gaps.append((res.objective - best) / best)
    gaps = np.array(gaps)
    # GSR may stop in a coordinate-wise optimum, but the paper finds it indistinguishable.
    assert np.all(gaps <= 0.02), gaps
    assert np.median(gaps) <= 1e-4, gaps


def test_one_sensor_is_the_exact_single_sensor_optimum(rng):
    A = random_prior_info(rng)
    c = np.array([[5.0, 1.0]])
    res = gauss_seidel(A, c, 1.2, 2.0, [[0.25, 2.0]])
    sol = solve_single_sensor(A, c[0], 1.2, 2.0, 0.25, 2.0)
    np.testing.assert_allclose(res.s[0], sol.s, atol=1e-12)


def test_sensor_that_cannot_see_closes_in(rng):
    A = random_prior_info(rng)
    c = np.array([[6.0, 0.0], [0.0, 7.0]])
    res = gauss_seidel(A, c, [1.0, 1.0], 2.0, [[0.25, 2.0], [0.0, 0.0]])
    np.testing.assert_allclose(res.s[1], [0.0, 6.0], atol=1e-12)


def test_case_iv_sensor_backs_off_and_others_still_optimise(rng):
    A = random_prior_info(rng)
    c = np.array([[0.5, 0.0], [6.0, 0.0]])
    res = gauss_seidel(A, c, [0.3, 1.0], [2.0, 2.0], [[0.25, 2.0], [0.25, 2.0]])
    assert facing_boundary(c[0], 0.3, 2.0) == ()  # case IV: empty feasible set
    np.testing.assert_allclose(res.s[0], [0.8, 0.0], atol=1e-12)
    # The other sensor optimises with the backing-off sensor's information folded in.
    folded = A + _info(res.s[:1], 0.25, 2.0)[0]
    sol = solve_single_sensor(folded, c[1], 1.0, 2.0, 0.25, 2.0)
    np.testing.assert_allclose(res.s[1], sol.s, atol=1e-9)
