"""Posterior position information (Z 21)–(Z 22) and the objective ``tr(I⁻¹)``.

Positions here are *relative to the predicted target*: ``s_i = p_Si(k+1) − p̂_T(k+1|k)`` (Z 4),
in metres. A sensor's information weights are ``(a_i, b_i) = (κ_d,i/σ_d,i², κ_θ,i/σ_θ,i²)``
(see :attr:`SensorModel.info_weights`); a sensor that cannot see the target has ``(0, 0)``.

Sensor ``i`` adds ``a_i s sᵀ/(sᵀs) + b_i J s sᵀ Jᵀ/(sᵀs)²`` to the prior information ``P_pp⁻¹``.
"""

from __future__ import annotations

import numpy as np

from ._checks import points, spd2
from .errors import TrackingArgumentError
from .models import J_ROT

__all__ = [
    "sensor_information",
    "posterior_information",
    "posterior_trace",
    "trace_of_inverse",
    "single_sensor_trace",
]


def _weights(owner: str, weights, count: int) -> np.ndarray:
    w = np.asarray(weights, dtype=float)
    if w.shape != (count, 2) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise TrackingArgumentError(
            f"{owner}: weights must be a finite, non-negative ({count}, 2) array of "
            f"(κ_d/σ_d², κ_θ/σ_θ²), got shape {w.shape}"
        )
    return w


def sensor_information(rel_positions, weights) -> np.ndarray:
    """Information each sensor adds about the target position, shape (M, 2, 2), 1/m².

    Args:
        rel_positions: (M, 2) sensor positions relative to the predicted target, m, non-zero.
        weights: (M, 2) ``(a_i, b_i)`` per sensor.
    """
    s = points("sensor_information", "rel_positions", rel_positions)
    w = _weights("sensor_information", weights, s.shape[0])
    ss = np.einsum("mi,mi->m", s, s)
    if np.any(ss == 0.0):
        raise TrackingArgumentError(
            "sensor_information: a sensor sits on the predicted target (s = 0)"
        )
    js = s @ J_ROT.T
    return (w[:, 0] / ss)[:, None, None] * np.einsum("mi,mj->mij", s, s) + (w[:, 1] / ss**2)[
        :, None, None
    ] * np.einsum("mi,mj->mij", js, js)


def posterior_information(prior_cov_pos, rel_positions, weights) -> np.ndarray:
    """``I = P_pp⁻¹ + Σ_i (sensor i's information)`` (Z 22), shape (2, 2), 1/m²."""
    prior = spd2("posterior_information", "prior_cov_pos", prior_cov_pos)
    return np.linalg.inv(prior) + sensor_information(rel_positions, weights).sum(axis=0)


def trace_of_inverse(info) -> np.ndarray | float:
    """``tr(I⁻¹)`` of one (2, 2) or a stack (..., 2, 2) of information matrices, m².

    For 2×2 matrices ``tr(I⁻¹) = tr(I)/det(I)``, which vectorises without a solve.
    """
    info = np.asarray(info, dtype=float)
    out = (info[..., 0, 0] + info[..., 1, 1]) / (
        info[..., 0, 0] * info[..., 1, 1] - info[..., 0, 1] * info[..., 1, 0]
    )
    return float(out) if out.ndim == 0 else out


def posterior_trace(prior_cov_pos, rel_positions, weights) -> float:
    """The objective of (Z 29): trace of the posterior position covariance, m²."""
    return trace_of_inverse(posterior_information(prior_cov_pos, rel_positions, weights))


def single_sensor_trace(prior_info: np.ndarray, a: float, b: float, s: np.ndarray) -> np.ndarray:
    """``tr((A + a uuᵀ + b vvᵀ/w)⁻¹)`` for one sensor at many candidate points, shape (n,).

    ``A`` is the (2, 2) prior information (other sensors folded in), ``s`` is (n, 2) in metres,
    ``w = sᵀs``, ``q = sᵀAs``. Because ``uuᵀ + vvᵀ = I``, the trace is the rational function

        f = w ((T + a) w + b) / ((D + a T) w² + a b w − a w q + b q),

    with ``T = tr A``, ``D = det A``: it depends on ``s`` only through ``w`` and ``q``. The
    single-sensor solver differentiates exactly this form along the boundary circles.
    """
    T = prior_info[0, 0] + prior_info[1, 1]
    D = prior_info[0, 0] * prior_info[1, 1] - prior_info[0, 1] * prior_info[1, 0]
    w = np.einsum("ni,ni->n", s, s)
    q = np.einsum("ni,ij,nj->n", s, prior_info, s)
    return w * ((T + a) * w + b) / ((D + a * T) * w * w + a * b * w - a * w * q + b * q)
