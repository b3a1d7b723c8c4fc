"""Avoidance and proximity objectives, their gradients and the δ-norm combination.

Thesis chapter 2 and (T 18), with ``P_ij = I``. Every function is vectorised over ``m`` pairs:
``d`` is an ``(m, 2)`` array of offsets ``d_ij = x_i − x_j`` in metres (``x_j`` another robot or an
obstacle), the radii are scalars or ``(m,)`` arrays in metres, and gradients are with respect to
``x_i``, shape ``(m, 2)``, in (objective units) per metre.

Avoidance, with ``D² = ‖d‖²``::

    v^a = ((D² − R²) / (D² − ρ²))²   for D < R,   0 for D >= R,
    ∇v^a = 4 (R² − ρ²)(D² − R²) / (D² − ρ²)³ · d,

where ``ρ = r`` for ``r < D < R`` (T 2), (T 4) and, for the gradient, ``ρ = k·r`` for ``D <= r``
(T 18). The value inside ``r`` has two variants (``inner_value``):

- ``"thesis"`` (default, SPEC §6 and the thesis DSP code): (T 2) as written,
  ``(min(0, (D² − R²)/(D² − r²)))²``, which is 0 inside ``r``. In the δ-norm (T 8) a pair's
  modified gradient is weighted by its value, so a pair inside ``r`` then pushes nothing: the
  thesis's own controller has this property (its runs never entered ``r``).
- ``"modified"``: the value also uses ``k·r``, so it is the objective whose gradient (T 18) is
  and the δ-norm keeps pushing a pair that is already too close apart, as (T 18) intends. A
  choice for robots that do get inside ``r`` (lag, faults).

Both the modified gradient and value are singular at ``D = k·r`` and point the wrong way below it
(with the thesis values ``k·r = 0.1`` m, well inside two robot footprints of ≈ 0.3 m). At ``D = r``
the value jumps from +∞ (from above) to 0 (thesis) or a finite value (modified).

Proximity (T 5)–(T 6)::

    v^p = max(0, D² − R̂²)²,   ∇v^p = 4 max(0, D² − R̂²) · d.

Combination (T 7)–(T 8), the δ-norm of the weighted objectives::

    v_i = (Σ_j (γ_ij v_ij)^δ)^(1/δ),   ∇v_i = v_i^(1−δ) Σ_j γ_ij^δ v_ij^(δ−1) ∇v_ij,

which for δ = 2 is ``∇v_i = (1/v_i) Σ_j γ_ij² v_ij ∇v_ij``; zero when ``v_i = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import ControllerParams

__all__ = [
    "avoidance_objective",
    "avoidance_gradient",
    "proximity_objective",
    "proximity_gradient",
    "delta_norm",
    "avoidance_proximity",
]


def _offsets(d: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(d, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"objectives: offsets d must have shape (m, 2) or (2,), got {np.shape(d)}")
    return arr


def _radius(name: str, value: ArrayLike, m: int) -> NDArray[np.float64]:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (m,)) if np.ndim(value) == 0 else \
        np.asarray(value, dtype=float)
    if arr.shape != (m,):
        raise ValueError(f"objectives: {name} must be a scalar or shape ({m},), got {np.shape(value)}")
    if not np.all(np.isfinite(arr) & (arr > 0)):
        raise ValueError(f"objectives: {name} must be finite and > 0, got {value!r}")
    return arr


def _check_avoidance(d, R, r, k):
    d = _offsets(d)
    m = d.shape[0]
    R = _radius("R", R, m)
    r = _radius("r", r, m)
    k = _radius("k", k, m)
    if np.any(r >= R):
        raise ValueError(f"objectives: need r < R for every pair, got r={r}, R={R}")
    if np.any(k >= 1):
        raise ValueError(f"objectives: inner factor k must be in (0, 1), got {k}")
    return d, R, r, k


INNER_VALUES = ("thesis", "modified")


def _inner_value(inner_value: str) -> bool:
    if inner_value not in INNER_VALUES:
        raise ValueError(f"objectives: inner_value must be one of {INNER_VALUES}, got {inner_value!r}")
    return inner_value == "modified"


def _avoidance(d, R, r, k, modified_value=False):
    """(values (m,), gradients (m, 2)) for checked arrays; the formulas live here only.
    modified_value: bool or (m,) bools, per pair (see the module docstring)."""
    D2 = np.einsum("ij,ij->i", d, d)
    R2 = R * R
    inside = D2 <= r * r
    rho2 = np.where(inside, (k * r) ** 2, r * r)
    active = D2 < R2
    with np.errstate(divide="ignore", invalid="ignore"):
        below = D2 - rho2
        ratio = (D2 - R2) / below
        values = np.where(active & ~(inside & ~np.asarray(modified_value, dtype=bool)), ratio * ratio, 0.0)
        scale = np.where(active, 4.0 * (R2 - rho2) * ratio / (below * below), 0.0)
    return values, scale[:, None] * d


def avoidance_objective(d: ArrayLike, R: ArrayLike, r: ArrayLike, k: ArrayLike = 0.2,
                        inner_value: str = "thesis") -> NDArray:
    """Avoidance objective ``v^a`` per pair, dimensionless, shape ``(m,)``.

    Args:
        d: ``(m, 2)`` offsets ``x_i − x_j``, metres.
        R: detection radius ``R_ij``, metres (scalar or ``(m,)``).
        r: safety radius ``r_ij < R_ij``, metres.
        k: inner factor ``k_ij ∈ (0, 1)`` of (T 18).
        inner_value: ``"thesis"`` (0 inside ``r``, (T 2)) or ``"modified"`` (``k·r`` inside ``r``).
    """
    return _avoidance(*_check_avoidance(d, R, r, k), _inner_value(inner_value))[0]


def avoidance_gradient(d: ArrayLike, R: ArrayLike, r: ArrayLike, k: ArrayLike = 0.2) -> NDArray:
    """Gradient of :func:`avoidance_objective` w.r.t. ``x_i``, 1/m, shape ``(m, 2)`` ((T 4), (T 18))."""
    return _avoidance(*_check_avoidance(d, R, r, k))[1]


def _proximity(d, R_hat):
    excess = np.maximum(0.0, np.einsum("ij,ij->i", d, d) - R_hat * R_hat)
    return excess * excess, (4.0 * excess)[:, None] * d


def proximity_objective(d: ArrayLike, R_hat: ArrayLike) -> NDArray:
    """Proximity objective ``v^p = max(0, ‖d‖² − R̂²)²`` per pair, m⁴, shape ``(m,)`` (T 5).

    Args:
        d: ``(m, 2)`` offsets ``x_i − x_j``, metres.
        R_hat: proximity radius ``R̂_ij``, metres (scalar or ``(m,)``).
    """
    d = _offsets(d)
    return _proximity(d, _radius("R_hat", R_hat, d.shape[0]))[0]


def proximity_gradient(d: ArrayLike, R_hat: ArrayLike) -> NDArray:
    """Gradient of :func:`proximity_objective` w.r.t. ``x_i``, m³, shape ``(m, 2)`` (T 6)."""
    d = _offsets(d)
    return _proximity(d, _radius("R_hat", R_hat, d.shape[0]))[1]


def delta_norm(
    values: ArrayLike, gradients: ArrayLike, gammas: ArrayLike, delta: float = 2.0
) -> tuple[float, NDArray[np.float64]]:
    """The δ-norm combination (T 7)–(T 8) and its gradient.

    Args:
        values: ``(m,)`` objectives ``v_ij >= 0``.
        gradients: ``(m, 2)`` their gradients ``∇v_ij`` w.r.t. ``x_i``.
        gammas: ``(m,)`` (or scalar) weights ``γ_ij >= 0``.
        delta: ``δ >= 1`` (thesis 2).

    Returns:
        ``(v_i, ∇v_i)``: the combined objective and its ``(2,)`` gradient; ``∇v_i = 0`` where
        ``v_i = 0`` (also for ``m = 0``).
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    m = v.shape[0]
    g = np.asarray(gradients, dtype=float)
    if g.shape != (m, 2) and not (m == 0 and g.size == 0):
        raise ValueError(f"delta_norm: gradients must have shape ({m}, 2), got {g.shape}")
    gam = np.broadcast_to(np.asarray(gammas, dtype=float), (m,))
    if not (np.isfinite(delta) and delta >= 1.0):
        raise ValueError(f"delta_norm: delta must be finite and >= 1, got {delta!r}")
    if np.any(v < 0) or np.any(gam < 0):
        raise ValueError("delta_norm: values and gammas must be >= 0")
    return _delta_norm(v, g, gam, float(delta))


def _delta_norm(v, g, gam, delta):
    weighted = gam * v
    if delta == 2.0:
        total = math.sqrt(float(np.dot(weighted, weighted)))
        if total == 0.0:
            return 0.0, np.zeros(2)
        return total, (gam * weighted) @ g / total
    total = float(np.sum(weighted ** delta) ** (1.0 / delta))
    if total == 0.0:
        return 0.0, np.zeros(2)
    coeff = gam ** delta * v ** (delta - 1.0)
    return total, total ** (1.0 - delta) * (coeff @ g)


def avoidance_proximity(
    position_m: ArrayLike,
    robots_m: Mapping[Hashable, ArrayLike],
    obstacles_m: Mapping[Hashable, ArrayLike],
    params: ControllerParams,
) -> tuple[float, NDArray[np.float64]]:
    """Robot ``i``'s combined avoidance/proximity objective ``v_i`` (T 8) and ``∇v_i``, ``(2,)``.

    Args:
        position_m: ``(2,)`` robot ``i``'s position, metres.
        robots_m: other robot id → ``(2,)`` position, metres; each pair's parameters from
            ``params.pair(id)`` (avoidance and proximity, each on or off).
        obstacles_m: obstacle id → ``(2,)`` position, metres; avoidance only, parameters from
            ``params.obstacle_pair(id)``.
        params: the robot's controller parameters (``δ`` from ``params.delta``).
    """
    x = np.asarray(position_m, dtype=float)
    if x.shape != (2,) or not np.all(np.isfinite(x)):
        raise ValueError(f"avoidance_proximity: position_m must be a finite (2,), got {position_m!r}")
    # Rows of (other x, other y, R, r, k, gamma) for avoidance, (other x, other y, R_hat, gamma)
    # for proximity; the parameters were checked when the dataclasses were made.
    av, px = [], []
    for name, items in (("robots_m", robots_m), ("obstacles_m", obstacles_m)):
        for key, pos in items.items():
            try:
                ox, oy = pos
                ox, oy = float(ox), float(oy)
            except (TypeError, ValueError):
                ox = oy = math.nan
            if not (math.isfinite(ox) and math.isfinite(oy)):
                raise ValueError(f"avoidance_proximity: {name}[{key!r}] must be a finite (2,), got {pos!r}")
            if name == "robots_m":
                pair = params.pair(key)
                avoid, prox = pair.avoidance, pair.proximity
            else:
                avoid, prox = params.obstacle_pair(key), None
            if avoid.enabled:
                av.append((ox, oy, avoid.detection_radius_m, avoid.safety_radius_m,
                           avoid.inner_factor, avoid.gamma, avoid.inner_value == "modified"))
            if prox is not None and prox.enabled:
                px.append((ox, oy, prox.radius_m, prox.gamma))
    if not av and not px:
        return 0.0, np.zeros(2)
    parts = []
    if av:
        rows = np.array(av)
        parts.append((*_avoidance(x - rows[:, :2], rows[:, 2], rows[:, 3], rows[:, 4], rows[:, 6] > 0.5), rows[:, 5]))
    if px:
        rows = np.array(px)
        parts.append((*_proximity(x - rows[:, :2], rows[:, 2]), rows[:, 3]))
    if len(parts) == 1:
        values, grads, gammas = parts[0]
    else:
        values, grads, gammas = (np.concatenate(z) for z in zip(*parts))
    return _delta_norm(values, grads, gammas, float(params.delta))
