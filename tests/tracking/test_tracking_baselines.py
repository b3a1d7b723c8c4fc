"""GBES, GDC and RM, and the geometry they share with the exact solver."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_helpers import random_geometry, random_prior_info
from testbed.tracking.baselines import gbes, gdc, random_motion
from testbed.tracking.geometry import (
    FeasibleCase,
    boundary_grid,
    classify,
    facing_boundary,
    is_feasible,
    project_to_feasible,
    random_boundary_point,
)
from testbed.tracking.objective import posterior_trace

CASES = (FeasibleCase.I, FeasibleCase.II, FeasibleCase.III)


@pytest.mark.parametrize("case", CASES)
def test_boundary_chain_is_continuous_feasible_and_faces_the_target(case, rng):
    for _ in range(20):
        c, r, rho = random_geometry(case, rng)
        arcs = facing_boundary(c, r, rho)
        assert classify(np.linalg.norm(c), r, rho) is case
        assert len(arcs) == {FeasibleCase.I: 1, FeasibleCase.II: 1, FeasibleCase.III: 3}[case]
        for arc in arcs:
            pts = arc.point(np.linspace(0.0, 1.0, 101))
            assert np.all(is_feasible(pts, c, r, rho, tol_m=1e-9))
            # Facing the target: the segment from O to the point meets the set only at the point
            # (the point halfway to O is infeasible).
            assert not np.any(is_feasible(0.999 * pts, c, r, rho, tol_m=0.0))
        for a, b in zip(arcs, arcs[1:]):
            np.testing.assert_allclose(a.point(1.0), b.point(0.0), atol=1e-9)


def test_boundary_grid_has_equal_arc_lengths(rng):
    c, r, rho = random_geometry(FeasibleCase.III, rng)
    arcs = facing_boundary(c, r, rho)
    total = sum(arc.length for arc in arcs)
    pts = boundary_grid(arcs, 24)
    assert pts.shape == (25, 2)
    # Chords of equal arcs on circles of two radii: compare arc lengths via a fine resampling.
    fine = boundary_grid(arcs, 24 * 200)
    seg = np.linalg.norm(np.diff(fine, axis=0), axis=1).reshape(24, 200).sum(axis=1)
    np.testing.assert_allclose(seg, total / 24, rtol=1e-4)
    np.testing.assert_allclose(fine[::200], pts, atol=1e-12)


def test_projection_is_the_nearest_feasible_point(rng):
    for case in CASES:
        for _ in range(8):
            c, r, rho = random_geometry(case, rng)
            p = c + rng.normal(size=2) * 2.0 * r
            proj = project_to_feasible(p, c, r, rho)
            assert is_feasible(proj, c, r, rho, tol_m=1e-9)
            ang = np.linspace(-np.pi, np.pi, 1440, endpoint=False)
            rad = np.linspace(0.0, r, 200)
            cloud = c + (rad[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], 1)[None]).reshape(-1, 2)
            cloud = cloud[is_feasible(cloud, c, r, rho, tol_m=0.0)]
            assert np.linalg.norm(proj - p) <= np.min(np.linalg.norm(cloud - p, axis=1)) + 1e-9
            assert np.linalg.norm(proj - p) >= np.min(np.linalg.norm(cloud - p, axis=1)) - 0.01 * r


def test_gbes_returns_the_best_grid_combination(rng):
    A = random_prior_info(rng)
    c = np.array([[4.0, 1.0], [-1.0, 5.0]])
    w = np.array([[0.25, 2.0], [0.0, 4.0]])
    r, rho = np.array([1.2, 1.2]), np.array([2.0, 2.0])
    s = gbes(A, c, r, rho, w, n_cells=8)
    grids = [boundary_grid(facing_boundary(c[i], r[i], rho[i]), 8) for i in range(2)]
    vals = {
        (i, j): posterior_trace(np.linalg.inv(A), np.array([p, q]), w)
        for i, p in enumerate(grids[0])
        for j, q in enumerate(grids[1])
    }
    i, j = min(vals, key=vals.get)
    np.testing.assert_allclose(s, [grids[0][i], grids[1][j]], atol=1e-12)


def test_gdc_is_feasible_and_improves_on_staying(rng):
    for _ in range(10):
        A = random_prior_info(rng)
        c = rng.uniform(3.0, 8.0, size=(3, 2)) * rng.choice([-1, 1], size=(3, 2))
        w = np.array([[0.25, 2.0], [0.0, 4.0], [0.5, 0.0]])
        s = gdc(A, c, 1.2, 2.0, w)
        for i in range(3):
            assert is_feasible(s[i], c[i], 1.2, 2.0, tol_m=1e-9)
        assert posterior_trace(np.linalg.inv(A), s, w) <= posterior_trace(np.linalg.inv(A), c, w)


def test_rm_is_on_the_boundary_and_reproducible(rng):
    c = np.array([[4.0, 1.0], [0.0, 3.0], [-2.5, 0.0]])
    r = np.array([1.2, 1.2, 1.2])
    rho = np.array([2.0, 2.0, 2.0])
    a = random_motion(c, r, rho, np.random.default_rng(7))
    b = random_motion(c, r, rho, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    for i in range(3):
        arcs = facing_boundary(c[i], r[i], rho[i])
        d = min(np.min(np.linalg.norm(arc.point(np.linspace(0, 1, 20001)) - a[i], axis=1)) for arc in arcs)
        assert d < 1e-3


def test_rm_is_uniform_along_the_arc():
    c, r, rho = np.array([6.0, 0.0]), 1.2, 2.0
    arcs = facing_boundary(c, r, rho)
    g = np.random.default_rng(3)
    pts = np.array([random_boundary_point(arcs, g) for _ in range(4000)])
    # Angle seen from C is uniform over the arc A-D-B (a single arc of C_r in case I).
    beta = np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0])
    beta = np.mod(beta, 2 * np.pi) - np.pi  # 0 at D
    half = abs(arcs[0].sweep_rad) / 2
    hist, _ = np.histogram(beta, bins=8, range=(-half, half))
    assert hist.min() > 0.8 * 500 and hist.max() < 1.2 * 500
