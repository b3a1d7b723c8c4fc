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
"""

from __future__ import annotations

import math

import numpy as np

from ._checks import finite_positive
from .errors import TrackingArgumentError
from .geometry import (
    FeasibleCase,
    boundary_grid,
    case_iv_point,
    classify,
    closest_point_to_target,
    facing_boundary,
    project_to_feasible,
    random_boundary_point,
)
from .gsr import check_team, sensor_info_2x2
from .objective import trace_of_inverse

__all__ = ["gbes", "gdc", "random_motion", "GBES_MAX_COMBINATIONS"]

#: GBES refuses problems with more grid combinations than this (memory and time).
GBES_MAX_COMBINATIONS = 5_000_000


def _fixed_choice(c: np.ndarray, r: float, rho: float, a: float, b: float) -> np.ndarray | None:
    """The forced move of a sensor that has no choice to make, else ``None``."""
    n = math.hypot(c[0], c[1])
    if classify(n, r, rho) is FeasibleCase.IV:
        return case_iv_point(c, r)
    if a == 0.0 and b == 0.0:
        return closest_point_to_target(c, r, rho)
    return None


def _info_stack(pts: np.ndarray, a: float, b: float) -> np.ndarray:
    """Information of one sensor at each of ``pts`` (K, 2) → (K, 2, 2)."""
    x, y = pts[:, 0], pts[:, 1]
    w = x * x + y * y
    ka = a / w
    kb = b / (w * w)
    out = np.empty((pts.shape[0], 2, 2))
    out[:, 0, 0] = ka * x * x + kb * y * y
    out[:, 1, 1] = ka * y * y + kb * x * x
    out[:, 0, 1] = out[:, 1, 0] = (ka - kb) * x * y
    return out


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
    owner = "gbes"
    A, c, r, rho, w = check_team(owner, prior_info, c, r, rho, weights)
    if isinstance(n_cells, bool) or not isinstance(n_cells, (int, np.integer)) or n_cells < 1:
        raise TrackingArgumentError(f"{owner}: n_cells must be an int >= 1, got {n_cells!r}")
    grids = []
    for i in range(c.shape[0]):
        fixed = _fixed_choice(c[i], r[i], rho[i], w[i, 0], w[i, 1])
        if fixed is not None:
            grids.append(fixed[None, :])
        else:
            grids.append(boundary_grid(facing_boundary(c[i], r[i], rho[i]), int(n_cells)))
    combos = math.prod(g.shape[0] for g in grids)
    if combos > GBES_MAX_COMBINATIONS:
        raise TrackingArgumentError(
            f"{owner}: {combos} grid combinations for {c.shape[0]} sensors exceed "
            f"GBES_MAX_COMBINATIONS={GBES_MAX_COMBINATIONS}; GBES is exponential in M"
        )
    total = A.reshape((1, 2, 2))
    for i, grid in enumerate(grids):
        info = _info_stack(grid, w[i, 0], w[i, 1]) if np.any(w[i]) else np.zeros((len(grid), 2, 2))
        # Outer sum: the combination axis grows by a factor len(grid) per sensor.
        total = (total[:, None] + info[None, :]).reshape((-1, 2, 2))
    best = int(np.argmin(trace_of_inverse(total)))
    idx = np.unravel_index(best, [g.shape[0] for g in grids])
    return np.array([grids[i][k] for i, k in enumerate(idx)])


def _objective_gradient(A: np.ndarray, s: np.ndarray, w: np.ndarray) -> np.ndarray:
    """∂ tr(I⁻¹)/∂s_i for every sensor, (M, 2), m.

    With the other sensors folded into ``A_i = I − info_i``, the objective is the rational
    function of ``w = sᵀs`` and ``q = sᵀA_i s`` of :func:`single_sensor_trace`, so
    ``∂f/∂s = 2 f_w s + 2 f_q A_i s``.
    """
    infos = np.array([sensor_info_2x2(x, y, a, b) for (x, y), (a, b) in zip(s, w)])
    total = A + infos.sum(axis=0)
    grad = np.zeros_like(s)
    for i in range(s.shape[0]):
        a, b = w[i]
        if a == 0.0 and b == 0.0:
            continue
        Ai = total - infos[i]
        T = Ai[0, 0] + Ai[1, 1]
        D = Ai[0, 0] * Ai[1, 1] - Ai[0, 1] * Ai[1, 0]
        si = s[i]
        As = Ai @ si
        ww = float(si @ si)
        q = float(si @ As)
        num = ww * ((T + a) * ww + b)
        den = ((D + a * T) * ww + a * b - a * q) * ww + b * q
        num_w = 2.0 * (T + a) * ww + b
        den_w = 2.0 * (D + a * T) * ww + a * b - a * q
        den_q = b - a * ww
        f_w = (num_w * den - num * den_w) / (den * den)
        f_q = -num * den_q / (den * den)
        grad[i] = 2.0 * f_w * si + 2.0 * f_q * As
    return grad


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
    ``s ← Π(s − step·∇f)`` ``iterations`` times or until no sensor moves more than 1 µm.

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
    m = c.shape[0]
    fixed = [_fixed_choice(c[i], r[i], rho[i], w[i, 0], w[i, 1]) for i in range(m)]
    s = np.array(
        [fixed[i] if fixed[i] is not None else project_to_feasible(c[i], c[i], r[i], rho[i]) for i in range(m)]
    )
    for _ in range(int(iterations)):
        grad = _objective_gradient(A, s, w)
        new = s.copy()
        for i in range(m):
            if fixed[i] is None:
                new[i] = project_to_feasible(s[i] - step * grad[i], c[i], r[i], rho[i])
        moved = float(np.max(np.hypot(*(new - s).T)))
        s = new
        if moved < 1e-6:
            break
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
    out = np.empty_like(c)
    for i in range(c.shape[0]):
        fixed = _fixed_choice(c[i], r[i], rho[i], w[i, 0], w[i, 1])
        out[i] = fixed if fixed is not None else random_boundary_point(
            facing_boundary(c[i], r[i], rho[i]), rng
        )
    return out
