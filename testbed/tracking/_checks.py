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
    if not np.all(np.isfinite(arr)):
        raise TrackingArgumentError(f"{owner}: {name} must be finite, got {arr!r}")
    return arr


def points(owner: str, name: str, value, count: int | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or (count is not None and arr.shape[0] != count):
        want = f"({count}, 2)" if count is not None else "(M, 2)"
        raise TrackingArgumentError(f"{owner}: {name} must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise TrackingArgumentError(f"{owner}: {name} must be finite")
    return arr


def spd2(owner: str, name: str, value) -> np.ndarray:
    """A symmetric positive-definite 2×2 matrix (symmetrised)."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2, 2):
        raise TrackingArgumentError(f"{owner}: {name} must have shape (2, 2), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise TrackingArgumentError(f"{owner}: {name} must be finite, got {arr.tolist()}")
    if not np.allclose(arr, arr.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(arr).max()))):
        raise TrackingArgumentError(f"{owner}: {name} must be symmetric, got {arr.tolist()}")
    arr = 0.5 * (arr + arr.T)
    if arr[0, 0] <= 0.0 or np.linalg.det(arr) <= 0.0:
        raise TrackingArgumentError(
            f"{owner}: {name} must be positive definite, got {arr.tolist()}"
        )
    return arr


def per_sensor(owner: str, name: str, value, count: int, positive: bool) -> np.ndarray:
    """A scalar broadcast to ``count`` sensors, or an array of shape (count,)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(count, float(arr))
    if arr.shape != (count,):
        raise TrackingArgumentError(
            f"{owner}: {name} must be a number or have shape ({count},), got shape {arr.shape}"
        )
    bad = ~np.isfinite(arr) | ((arr <= 0.0) if positive else (arr < 0.0))
    if np.any(bad):
        rel = "> 0" if positive else ">= 0"
        raise TrackingArgumentError(
            f"{owner}: every {name} must be finite and {rel}, got {arr[bad].tolist()}"
        )
    return arr
