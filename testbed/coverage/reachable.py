"""Which nodes of the domain a robot can sense at all while it keeps out of the obstacles' safety
discs, and the coverage error no controller can go below because of the others.

A robot never inside ``r`` of an obstacle's centre stands outside every disc of radius ``r``
about the obstacles; with sensing radius ``R_s`` it senses a node (at a positive rate) only from
within ``R_s`` of it. A node is reachable when some allowed position lies within ``R_s``. With
the thesis's ``r = 0.5`` m and ``R_s = 0.25`` m, every node within 0.25 m of an obstacle's
centre stays empty whatever the robots do: on the thesis grid with its two obstacles that is 404
nodes and an error floor of 0.016 (:func:`error_floor`), above the thesis's satisfactory 0.001.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .grid import Grid

__all__ = ["reachable_nodes", "error_floor"]

_DIRECTIONS = 64
_REACH = (0.5, 0.9, 0.999)  # fractions of R_s at which positions off the node are tried


def reachable_nodes(grid: Grid, obstacles_m: ArrayLike, keep_out_m: float, sensing_radius_m: float) -> NDArray[np.bool_]:
    """``(n_rows, n_cols)`` True where a robot outside every obstacle's ``keep_out_m`` disc can be
    within ``sensing_radius_m`` of the node.

    Exact for one obstacle near a node (the position straight away from it is always tried);
    where several keep-out discs overlap, candidate positions on rings about the node are tried
    (64 directions at 0.5, 0.9 and 0.999 of the sensing radius; at 0.999 the sensing rate is
    4e-6 of its peak, nothing over a run).
    """
    obs = np.asarray(obstacles_m, dtype=float).reshape(-1, 2)
    if not (keep_out_m >= 0 and sensing_radius_m > 0):
        raise ValueError(f"reachable_nodes: need keep_out_m >= 0 and sensing_radius_m > 0, got {keep_out_m}, {sensing_radius_m}")
    if len(obs) == 0 or keep_out_m == 0:
        return np.ones(grid.shape, dtype=bool)
    nx, ny = np.meshgrid(grid.x_m, grid.y_m)
    nodes = np.stack([nx.ravel(), ny.ravel()], axis=1)                        # (N, 2)
    dist = np.hypot(nodes[:, None, 0] - obs[None, :, 0], nodes[:, None, 1] - obs[None, :, 1])
    ok = np.all(dist >= keep_out_m, axis=1)            # a robot may stand on the node itself
    todo = np.flatnonzero(~ok)
    pts = nodes[todo]
    rel = pts[:, None, :] - obs[None, :, :]                                    # (n, O, 2)
    away = rel[np.arange(len(pts)), np.argmin(dist[todo], axis=1)]
    norm = np.hypot(away[:, 0], away[:, 1])
    away = np.where(norm[:, None] > 0, away / np.where(norm > 0, norm, 1.0)[:, None], [1.0, 0.0])
    angles = np.linspace(0.0, 2 * np.pi, _DIRECTIONS, endpoint=False)
    ring = np.broadcast_to(np.stack([np.cos(angles), np.sin(angles)], 1), (len(pts), _DIRECTIONS, 2))
    dirs = np.concatenate([away[:, None, :], ring], axis=1)                   # (n, K, 2)
    hit = np.zeros(len(pts), dtype=bool)
    for f in _REACH:
        cand = pts[:, None, :] + f * sensing_radius_m * dirs
        d = np.hypot(cand[:, :, None, 0] - obs[None, None, :, 0], cand[:, :, None, 1] - obs[None, None, :, 1])
        hit |= np.all(d >= keep_out_m, axis=2).any(axis=1)
    ok[todo] = hit
    return ok.reshape(grid.shape)


def error_floor(grid: Grid, reachable: NDArray[np.bool_], area_m2: float | None = None) -> float:
    """The coverage error with every reachable node at ``C*`` and the others empty: no run can go
    below it. ``area_m2`` as in :func:`testbed.coverage.maps.coverage_error`."""
    w = grid.weights_m2
    norm = float(w.sum()) if area_m2 is None else float(area_m2)
    return float(np.sum(w * ~reachable) / norm)
