"""Argument checks shared by the SLAM modules (private)."""

from __future__ import annotations

import math

import numpy as np

from .errors import SlamArgumentError


def number(owner: str, name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise SlamArgumentError(f"{owner}: {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SlamArgumentError(f"{owner}: {name} must be finite, got {value!r}")
    return value


def positive(owner: str, name: str, value, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise SlamArgumentError(f"{owner}: {name} must be a number, got {value!r}")
    value = float(value)
    ok = value > 0.0 and (math.isfinite(value) or (allow_inf and value == math.inf))
    if not ok:
        want = "a number > 0 (inf allowed)" if allow_inf else "a finite number > 0"
        raise SlamArgumentError(f"{owner}: {name} must be {want}, got {value!r}")
    return value


def nonnegative(owner: str, name: str, value) -> float:
    value = number(owner, name, value)
    if value < 0.0:
        raise SlamArgumentError(f"{owner}: {name} must be a finite number >= 0, got {value!r}")
    return value


def count(owner: str, name: str, value, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise SlamArgumentError(f"{owner}: {name} must be an int >= {minimum}, got {value!r}")
    return int(value)


def vector(owner: str, name: str, value, size: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise SlamArgumentError(f"{owner}: {name} must have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise SlamArgumentError(f"{owner}: {name} must be finite, got {arr.tolist()}")
    return arr


def points(owner: str, name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise SlamArgumentError(f"{owner}: {name} must have shape (M, 2), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise SlamArgumentError(f"{owner}: {name} must be finite")
    return arr


def spd(owner: str, name: str, value, size: int) -> np.ndarray:
    """A finite symmetric positive-definite ``size``×``size`` matrix (returned symmetrised)."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size, size):
        raise SlamArgumentError(
            f"{owner}: {name} must have shape ({size}, {size}), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise SlamArgumentError(f"{owner}: {name} must be finite")
    scale = max(1.0, float(np.abs(arr).max()))
    if not np.allclose(arr, arr.T, rtol=1e-9, atol=1e-12 * scale):
        raise SlamArgumentError(f"{owner}: {name} must be symmetric")
    arr = 0.5 * (arr + arr.T)
    low = float(np.linalg.eigvalsh(arr)[0])
    if low <= 0.0:
        raise SlamArgumentError(
            f"{owner}: {name} must be positive definite, got smallest eigenvalue {low:.3g}"
        )
    return arr
