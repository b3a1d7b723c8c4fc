"""The sensing function (T 10) and its derivative.

``S_i(p) = M_i/R_i⁴ · max(0, R_i² − p)²`` with ``p = ‖x_i − x̃‖²`` in m², ``M_i`` the peak sensing
rate (coverage units per second) and ``R_i`` the sensing radius in metres;
``S_i'(p) = dS_i/dp = −2 M_i/R_i⁴ · max(0, R_i² − p)``, coverage units per second per m².
``S_i`` is continuously differentiable in ``x_i`` (``∂S_i/∂x_i = 2 S_i'(p) (x_i − x̃)``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import SensingParams

__all__ = ["sensing", "sensing_derivative"]


def sensing(p: ArrayLike, params: SensingParams) -> NDArray[np.float64]:
    """``S_i(p)``, coverage units per second, same shape as ``p`` (squared distances, m², >= 0)."""
    p = np.asarray(p, dtype=float)
    if np.any(p < 0):
        raise ValueError("sensing: p is a squared distance and must be >= 0")
    gap = np.maximum(0.0, params.radius_m ** 2 - p)
    return params.peak / params.radius_m ** 4 * gap * gap


def sensing_derivative(p: ArrayLike, params: SensingParams) -> NDArray[np.float64]:
    """``S_i'(p) = dS_i/dp``, coverage units per second per m², same shape as ``p``."""
    p = np.asarray(p, dtype=float)
    if np.any(p < 0):
        raise ValueError("sensing_derivative: p is a squared distance and must be >= 0")
    return -2.0 * params.peak / params.radius_m ** 4 * np.maximum(0.0, params.radius_m ** 2 - p)
