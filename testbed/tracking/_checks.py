"""Argument checks shared by the tracking modules (private)."""

from __future__ import annotations

import math

import numpy as np

from .errors import TrackingArgumentError


def finite_positive(owner: str, name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TrackingArgumentError(f"{owner}: {name} must be a number, got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise TrackingArgumentError(f"{owner}: {name} must be a finite number > 0, got {value!r}")
    return value


def finite_nonnegative(owner: str, name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TrackingArgumentError(f"{owner}: {name} must be a number, got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value >= 0.0):
        raise TrackingArgumentError(f"{owner}: {name} must be a finite number >= 0, got {value!r}")
    return value


def vector(owner: str, name: str, value, size: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise TrackingArgumentError(
            f"{owner}: {name} must have shape ({size},), got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise TrackingArgumentError(f"{owner}: {name} must be finite, got {arr!r}")
    return arr


def points(owner: str, name: str, value, count: int | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or (count is not None and arr.shape[0] != count):
        want = f"({count}, 2)" if count is not None else "(M, 2)"
        raise TrackingArgumentError(f"{owner}: {name} must have shape {want}, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise TrackingArgumentError(f"{owner}: {name} must be finite")
    return arr


def spd2(owner: str, name: str, value) -> np.ndarray:
    """A symmetric positive-definite 2×2 matrix (symmetrised)."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2, 2):
        raise TrackingArgumentError(f"{owner}: {name} must have shape (2, 2), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise TrackingArgumentError(f"{owner}: {name} must be finite, got {arr.tolist()}")
    # np.allclose(arr, arr.T, rtol=1e-9, atol=1e-12·max(1, max|arr|)) written out for the one
    # pair it compares: the planners check a prior every step, and allclose costs more than
    # a whole small plan.
    a00, a01, a10, a11 = float(arr[0, 0]), float(arr[0, 1]), float(arr[1, 0]), float(arr[1, 1])
    atol = 1e-12 * max(1.0, abs(a00), abs(a01), abs(a10), abs(a11))
    gap = abs(a01 - a10)
    if gap > atol + 1e-9 * abs(a10) or gap > atol + 1e-9 * abs(a01):
        raise TrackingArgumentError(f"{owner}: {name} must be symmetric, got {arr.tolist()}")
    arr = 0.5 * (arr + arr.T)
    if arr[0, 0] <= 0.0 or arr[0, 0] * arr[1, 1] - arr[0, 1] * arr[1, 0] <= 0.0:
        raise TrackingArgumentError(
            f"{owner}: {name} must be positive definite, got {arr.tolist()}"
        )
    return arr


def per_sensor(owner: str, name: str, value, count: int, positive: bool) -> np.ndarray:
    """A scalar broadcast to ``count`` sensors, or an array of shape (count,)."""
    if isinstance(value, (float, int)) and not isinstance(value, bool):
        # The common case (one v_max, one rho for a team) without the array round trip.
        v = float(value)
        if math.isfinite(v) and (v > 0.0 if positive else v >= 0.0):
            return np.full(count, v)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(count, float(arr))
    if arr.shape != (count,):
        raise TrackingArgumentError(
            f"{owner}: {name} must be a number or have shape ({count},), got shape {arr.shape}"
        )
    bad = ~np.isfinite(arr) | ((arr <= 0.0) if positive else (arr < 0.0))
    if bad.any():
        rel = "> 0" if positive else ">= 0"
        raise TrackingArgumentError(
            f"{owner}: every {name} must be finite and {rel}, got {arr[bad].tolist()}"
        )
    return arr


def team_arrays(owner: str, c, r, rho, weights) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The per-sensor arrays every multi-sensor solver takes, checked: positions c (M, 2), step
    radii r (M,) clipped to ‖c_i‖ (a step may not pass the target), keep-out radii rho (M,) and
    weights (M, 2)."""
    c = points(owner, "c", c)
    m = c.shape[0]
    if m == 0:
        raise TrackingArgumentError(f"{owner}: need at least one sensor, got c of shape {c.shape}")
    r = per_sensor(owner, "r", r, m, positive=False)
    rho = per_sensor(owner, "rho", rho, m, positive=True)
    norms = np.hypot(c[:, 0], c[:, 1])
    if np.any(r > norms * (1.0 + 1e-12) + 1e-15):
        raise TrackingArgumentError(
            f"{owner}: r must not exceed ‖c‖ (use step_radius: r = min(v_max δt, ‖c‖)), "
            f"got r={r.tolist()} for ‖c‖={norms.tolist()}"
        )
    w = np.asarray(weights, dtype=float)
    if w.shape != (m, 2) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise TrackingArgumentError(
            f"{owner}: weights must be a finite, non-negative ({m}, 2) array of "
            f"(κ_d/σ_d², κ_θ/σ_θ²), got shape {w.shape}"
        )
    return c, np.minimum(r, norms), rho, w
