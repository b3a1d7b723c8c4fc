"""The paper's comparison methods (Z §VI): GBES, GDC and RM.

All take the same arrays as :func:`~testbed.tracking.gsr.gauss_seidel` (positions relative to
the predicted target) and return ``(M, 2)`` relative next positions.

- GBES, grid-based exhaustive search: each sensor's target-facing boundary Θ is cut into
  ``n_cells`` (24) arcs of equal length; all combinations of the cut points are tried.
  Cost exponential in M (``(n_cells + 1)^M``).
- GDC, gradient descent with constant step (50, as in the paper's ref. [13]): steepest descent
  on all sensors at once, each iterate projected onto the (non-convex) feasible sets.
- RM, random motion: each sensor moves to a point of Θ drawn uniformly by arc length.

A sensor whose feasible set is empty (case IV) moves straight away by ``r`` in every method; one
with zero weights (cannot see the target) moves towards the prediction.

GBES's search and GDC's iterations run compiled (:mod:`~testbed.tracking._kernels`), in the same
order and arithmetic as the numpy they replaced: GBES's combination sums and GDC's steps agree
with it to the last bits. Each public function checks its arguments; the planner, which has
checked them once, calls the private cores.
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels
from ._checks import finite_positive
from .errors import TrackingArgumentError
from .geometry import _facing_boundary, boundary_grid
from .gsr import check_team

__all__ = ["gbes", "gdc", "random_motion", "GBES_MAX_COMBINATIONS"]

#: GBES refuses problems with more grid combinations than this (memory and time).
GBES_MAX_COMBINATIONS = 5_000_000


def _fixed_moves(c: np.ndarray, r: np.ndarray, rho: np.ndarray, w: np.ndarray):
    """The sensors with no choice to make and their forced moves: ``(fixed (M,), moves (M, 2))``.

    Case IV (empty feasible set): straight away by ``r`` (on the prediction itself: stay); a
    sensor that cannot see: to the feasible point closest to the prediction (Z Remark 2). Rows
    of sensors that have a choice are left 0.
    """
    n = np.hypot(c[:, 0], c[:, 1])
    empty = rho > n + r  # classify(...) is FeasibleCase.IV
    blind = ~empty & (w[:, 0] == 0.0) & (w[:, 1] == 0.0)
    moves = np.zeros_like(c)
    with np.errstate(divide="ignore", invalid="ignore"):
        away = np.where(n > 0.0, (n + r) / n, 1.0)
        closer = np.maximum(n - r, rho) / n
    moves[empty] = c[empty] * away[empty, None]
    moves[blind] = c[blind] * closer[blind, None]
    return empty | blind, moves


def _check_cells(owner: str, n_cells) -> int:
    if isinstance(n_cells, bool) or not isinstance(n_cells, (int, np.integer)) or n_cells < 1:
        raise TrackingArgumentError(f"{owner}: n_cells must be an int >= 1, got {n_cells!r}")
    return int(n_cells)


def gbes(prior_info, c, r, rho, weights, n_cells: int = 24) -> np.ndarray:
    """Grid-based exhaustive search over every combination of the sensors' boundary grids.

    Args:
        prior_info: (2, 2) prior position information, 1/m².
        c: (M, 2) current positions relative to the predicted target, m.
        r, rho: (M,) or scalar step and keep-out radii, m.
        weights: (M, 2) ``(κ_d/σ_d², κ_θ/σ_θ²)``.
        n_cells: equal-length arcs per sensor (the paper: 24), giving ``n_cells + 1`` points.

    Returns:
        (M, 2) best combination found, relative to the predicted target, m.
    """
    A, c, r, rho, w = check_team("gbes", prior_info, c, r, rho, weights)
    return _gbes(A, c, r, rho, w, _check_cells("gbes", n_cells))


def _gbes(A, c, r, rho, w, n_cells: int) -> np.ndarray:
    fixed, moves = _fixed_moves(c, r, rho, w)
    grids = []
    for i in range(c.shape[0]):
        if fixed[i]:
            grids.append(moves[i][None, :])
        else:
            grids.append(boundary_grid(_facing_boundary(c[i], float(r[i]), float(rho[i])), n_cells))
    sizes = np.array([g.shape[0] for g in grids])
    combos = math.prod(sizes.tolist())
    if combos > GBES_MAX_COMBINATIONS:
        raise TrackingArgumentError(
            f"gbes: {combos} grid combinations for {c.shape[0]} sensors exceed "
            f"GBES_MAX_COMBINATIONS={GBES_MAX_COMBINATIONS}; GBES is exponential in M"
        )
    padded = np.zeros((len(grids), int(sizes.max()), 2))
    for i, g in enumerate(grids):
        padded[i, : g.shape[0]] = g
    idx = np.empty(len(grids), dtype=np.int64)
    _kernels.exhaustive_search(_entries(A), padded, sizes.astype(np.int64), np.ascontiguousarray(w, dtype=float), idx)
    return np.array([grids[i][k] for i, k in enumerate(idx)])


def _entries(A: np.ndarray) -> np.ndarray:
    """A symmetric 2×2 matrix as the kernels take it, ``(a00, a01, a11)``."""
    return np.array([A[0, 0], A[0, 1], A[1, 1]])


def gdc(
    prior_info,
    c,
    r,
    rho,
    weights,
    step: float = 50.0,
    iterations: int = 10,
) -> np.ndarray:
    """Projected steepest descent with a constant step (the paper's GDC baseline).

    Starts from every sensor staying (projected onto its feasible set) and repeats
    ``s ← Π(s − step·∇f)`` ``iterations`` times or until no sensor moves more than 1 µm; the
    gradient of each sensor is that of the objective with the others folded into its prior,
    ``∂f/∂s = 2 f_w s + 2 f_q A_i s`` of the rational form of
    :func:`~testbed.tracking.objective.single_sensor_trace`.

    Args:
        step: constant step size (m per (m²/m) of gradient; the paper: 50).
        iterations: maximum number of descent steps.

    Other arguments as :func:`gbes`. Returns (M, 2) relative next positions, m.
    """
    owner = "gdc"
    A, c, r, rho, w = check_team(owner, prior_info, c, r, rho, weights)
    step = finite_positive(owner, "step", step)
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 1:
        raise TrackingArgumentError(f"{owner}: iterations must be an int >= 1, got {iterations!r}")
    return _gdc(A, c, r, rho, w, step, int(iterations))


def _gdc(A, c, r, rho, w, step: float, iterations: int) -> np.ndarray:
    c, r, rho, w = (np.ascontiguousarray(v, dtype=float) for v in (c, r, rho, w))
    fixed, s = _fixed_moves(c, r, rho, w)
    free = ~fixed
    for i in np.flatnonzero(free):
        s[i] = _kernels.project(c[i, 0], c[i, 1], c[i, 0], c[i, 1], r[i], rho[i])
    _kernels.projected_descent(_entries(A), c, r, rho, w, free, float(step), int(iterations), s)
    return s


def random_motion(c, r, rho, rng: np.random.Generator, weights=None) -> np.ndarray:
    """Each sensor moves to a uniformly random point of its boundary Θ (the paper's RM).

    Args:
        c: (M, 2) current positions relative to the predicted target, m.
        r, rho: (M,) or scalar step and keep-out radii, m.
        rng: the random source.
        weights: optional (M, 2) information weights; a sensor with ``(0, 0)`` closes in on the
            prediction instead.

    Returns:
        (M, 2) relative next positions, m.
    """
    owner = "random_motion"
    if not isinstance(rng, np.random.Generator):
        raise TrackingArgumentError(
            f"{owner}: rng must be a numpy.random.Generator, got {type(rng).__name__}"
        )
    cc = np.asarray(c, dtype=float)
    m = cc.shape[0] if cc.ndim == 2 else 0
    if weights is None:
        weights = np.ones((m, 2))
    _, c, r, rho, w = check_team(owner, np.eye(2), c, r, rho, weights)
    return _random_motion(c, r, rho, rng, w)


def _random_motion(c, r, rho, rng: np.random.Generator, w) -> np.ndarray:
    fixed, out = _fixed_moves(c, r, rho, w)
    free = ~fixed
    # One uniform draw per sensor that has a choice, in sensor order: rng.random(k) draws what
    # k calls of rng.uniform(0, length) would, and length·u is that call's value.
    u = rng.random(int(free.sum()))
    points = np.empty((u.size, 2))
    _kernels.boundary_points(np.ascontiguousarray(c[free]), np.ascontiguousarray(r[free]),
                             np.ascontiguousarray(rho[free]), u, points)
    out[free] = points
    return out
