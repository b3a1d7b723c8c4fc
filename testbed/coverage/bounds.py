"""How fast any controller could cover the domain: bounds from the sensing function alone.

With ``S(p) = M (1 − p²/R²)²`` inside ``R`` (T 10) a robot adds ``∬ S dA = M π R² / 3`` coverage
units · m² per second wherever it is. The error ``e`` (phi = 1) is convex in the map, so the least
total coverage with ``e <= e*`` is a uniform map at ``C* (1 − e*^(1/3))``; the robots cannot
deliver it faster than :func:`dose_bound_s`. A sweep of straight lanes at one speed wastes some
of it where lanes overlap past ``C*``; :func:`best_lanes` finds the lane spacing and speed that
waste least (no turns, no safety terms, no obstacles: what a perfect lawnmower would need).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .grid import Grid
from .params import SensingParams

__all__ = ["dose_rate", "dose_bound_s", "lane_dose", "Lanes", "best_lanes"]


def dose_rate(sensing: SensingParams) -> float:
    """``∬ S dA = M π R² / 3`` [coverage units · m² / s]."""
    return sensing.peak * math.pi * sensing.radius_m ** 2 / 3.0


def dose_bound_s(grid: Grid, c_star: float, sensing: SensingParams, robots: int, error: float) -> float:
    """The least time [s] in which ``robots`` robots can bring the error below ``error``."""
    need = c_star * (1.0 - error ** (1.0 / 3.0)) * float(grid.weights_m2.sum())
    return need / (robots * dose_rate(sensing))


def lane_dose(offset_m: np.ndarray, speed_mps: float, sensing: SensingParams) -> np.ndarray:
    """Coverage a straight pass at ``speed_mps`` leaves at ``offset_m`` from its line:
    ``(M / v) ∫ (1 − (d² + x²)/R²)² dx = (16/15) (M / v) a⁵ / R⁴``, ``a² = R² − d²``."""
    r = sensing.radius_m
    a2 = np.clip(r * r - np.asarray(offset_m, dtype=float) ** 2, 0.0, None)
    return (16.0 / 15.0) * (sensing.peak / speed_mps) * a2 ** 2.5 / r ** 4


class Lanes(NamedTuple):
    time_s: float       # sweep time shared by the robots (lane lengths over the speed) [s]
    spacing_m: float    # between neighbouring lanes [m]
    speed_mps: float
    lanes: int
    error: float        # the error the sweep leaves (phi = 1)


def best_lanes(grid: Grid, c_star: float, sensing: SensingParams, robots: int, error: float,
               spacings_m=np.arange(0.05, 0.5, 0.005), speeds_mps=np.arange(0.01, 0.3, 0.001)) -> Lanes | None:
    """The quickest sweep of lanes along x, evenly spread over the nodes' y span from edge to
    edge, each run ``R`` past both ends (so the nodes at the ends get a full pass), that brings
    the error below ``error``; ``None`` if no spacing and speed tried does."""
    y = grid.y_m
    w = np.full(len(y), 1.0)
    w[[0, -1]] = 0.5
    width, length = float(y[-1] - y[0]), float(grid.x_m[-1] - grid.x_m[0])
    best = None
    fastest_first = sorted(speeds_mps, reverse=True)
    for s in spacings_m:
        n = int(math.ceil(width / s)) + 1
        lines = np.linspace(y[0], y[-1], n)
        per_speed = lane_dose(y[None, :] - lines[:, None], 1.0, sensing).sum(axis=0)  # the dose at v = 1
        for v in fastest_first:
            q = np.minimum(c_star, per_speed / v)
            e = float(np.sum(w * ((c_star - q) / c_star) ** 3) / np.sum(w))
            if e < error:
                t = n * (length + 2 * sensing.radius_m) / v / robots
                if best is None or t < best.time_s:
                    best = Lanes(t, float(s), float(v), n, e)
                break  # the fastest speed that meets the error is this spacing's best
    return best
