"""Shared helpers of the tracking tests: random instances and a dense brute-force search."""

from __future__ import annotations

import numpy as np
import pytest

from testbed.tracking.geometry import FeasibleCase, is_feasible
from testbed.tracking.objective import single_sensor_trace

KINDS = ("distance+bearing", "bearing", "distance")


def weights_for(kind: str, rng: np.random.Generator) -> tuple[float, float]:
    a = 1.0 / rng.uniform(0.3, 4.0) if kind != "bearing" else 0.0
    b = 1.0 / rng.uniform(0.05, 1.0) if kind != "distance" else 0.0
    return a, b


def random_prior_info(rng: np.random.Generator, isotropic: bool = False) -> np.ndarray:
    if isotropic:
        return rng.uniform(0.05, 2.0) * np.eye(2)
    lam = rng.uniform(0.05, 2.0, size=2)
    th = rng.uniform(0.0, np.pi)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return R @ np.diag(lam) @ R.T


def random_geometry(case: FeasibleCase, rng: np.random.Generator) -> tuple[np.ndarray, float, float]:
    """(c, r, ρ) whose feasible set is in ``case``."""
    n = rng.uniform(1.0, 6.0)
    phi = rng.uniform(-np.pi, np.pi)
    c = n * np.array([np.cos(phi), np.sin(phi)])
    r = rng.uniform(0.1, 0.95) * n
    tau = np.sqrt(n * n - r * r)
    lo, hi = {
        FeasibleCase.I: (0.02, n - r),
        FeasibleCase.III: (n - r, tau),
        FeasibleCase.II: (tau, n + r),
        FeasibleCase.IV: (n + r, n + r + 2.0),
    }[case]
    rho = rng.uniform(lo + 1e-6 * (hi - lo), hi - 1e-6 * (hi - lo))
    return c, r, rho


def brute_force(A, a, b, c, r, rho, n_ang: int = 720, n_rad: int = 60):
    """Minimum of the objective over a dense polar grid of the feasible set (interior too),
    plus dense samples of both boundary circles. Returns (f_min, s_min, f_interior_min)."""
    ang = np.linspace(-np.pi, np.pi, n_ang, endpoint=False)
    e = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    rad = np.linspace(0.0, r, n_rad + 1)
    disk = c + (rad[:, None, None] * e[None]).reshape(-1, 2)
    fine = np.linspace(-np.pi, np.pi, 8 * n_ang, endpoint=False)
    ef = np.stack([np.cos(fine), np.sin(fine)], axis=1)
    pts = np.vstack([disk, c + r * ef, rho * ef])
    pts = pts[is_feasible(pts, c, r, rho, tol_m=0.0)]
    f = single_sensor_trace(A, a, b, pts)
    interior = (np.linalg.norm(pts - c, axis=1) < r * (1 - 1e-3)) & (
        np.linalg.norm(pts, axis=1) > rho * (1 + 1e-3)
    )
    k = int(np.argmin(f))
    return float(f[k]), pts[k], float(f[interior].min()) if np.any(interior) else np.inf
