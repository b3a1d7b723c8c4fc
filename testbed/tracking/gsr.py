"""Gauss–Seidel relaxation for many sensors (Z §V, Algorithm 1).

Minimises ``tr(I⁻¹)`` (Z 29) over all sensors' next positions by cyclic coordinate descent:
starting from every sensor staying where it is, sensor ``i`` is moved to the *exact* optimum of
its own one-sensor problem (:mod:`~testbed.tracking.single_sensor`) with every other sensor's
information folded into the prior (Z 64)–(Z 65). A sweep visits every sensor once; sweeps repeat
until 4 have run or the objective changed by less than 1 % in the last one.

Cost is linear in the number of sensors M: the folded prior of sensor ``i`` is the running total
minus its own term (O(1)), and each single-sensor solve is a fixed amount of work. The sweeps run
as one compiled call (:func:`testbed.tracking._kernels.gauss_seidel`): the sensors are visited in
order, each solve seeing the ones before it already moved, exactly as Algorithm 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _kernels
from ._checks import spd2, team_arrays
from .errors import TrackingArgumentError

__all__ = ["GSRResult", "gauss_seidel", "sensor_info_2x2"]


@dataclass(frozen=True)
class GSRResult:
    """Result of :func:`gauss_seidel`.

    Attributes:
        s: (M, 2) next positions relative to the predicted target, m.
        objective: ``tr(I⁻¹)`` at ``s``, m².
        sweeps: number of sweeps run (1 to ``max_sweeps``).
        history: objective at the start and after each sweep, m² (length ``sweeps + 1``).
    """

    s: np.ndarray
    objective: float
    sweeps: int
    history: tuple[float, ...]


def sensor_info_2x2(x: float, y: float, a: float, b: float) -> np.ndarray:
    """One sensor's information ``a ssᵀ/w + b JssᵀJᵀ/w²`` at ``s = (x, y)``, (2, 2), 1/m².

    A sensor exactly on the predicted target (``s = 0``) is given no information rather than an
    infinite bearing term.
    """
    w = x * x + y * y
    if w == 0.0:
        return np.zeros((2, 2))
    ka = a / w
    kb = b / (w * w)
    xy = (ka - kb) * x * y
    return np.array([[ka * x * x + kb * y * y, xy], [xy, ka * y * y + kb * x * x]])


def check_team(owner: str, prior_info, c, r, rho, weights):
    """Validate the arrays shared by the multi-sensor optimisers; returns them as floats."""
    A = spd2(owner, "prior_info", prior_info)
    return (A, *team_arrays(owner, c, r, rho, weights))


def gauss_seidel(
    prior_info,
    c,
    r,
    rho,
    weights,
    max_sweeps: int = 4,
    rel_tol: float = 0.01,
) -> GSRResult:
    """Algorithm 1 of the paper.

    Args:
        prior_info: (2, 2) prior position information ``P_pp(k+1|k)⁻¹``, 1/m².
        c: (M, 2) current sensor positions relative to the predicted target, m.
        r: (M,) or scalar step radii ``min(v_max δt, ‖c_i‖)``, m.
        rho: (M,) or scalar keep-out radii, m, > 0.
        weights: (M, 2) ``(κ_d/σ_d², κ_θ/σ_θ²)`` per sensor; ``(0, 0)`` for a sensor that will
            not see the target (it then closes in on the prediction, Z Remark 2).
        max_sweeps: at most this many sweeps (the paper: 4).
        rel_tol: stop after a sweep that changed the objective by less than this fraction.

    Returns:
        The relative next positions, their objective and the sweep history.
    """
    owner = "gauss_seidel"
    A, c, r, rho, w = check_team(owner, prior_info, c, r, rho, weights)
    if isinstance(max_sweeps, bool) or not isinstance(max_sweeps, (int, np.integer)) or max_sweeps < 1:
        raise TrackingArgumentError(f"{owner}: max_sweeps must be an int >= 1, got {max_sweeps!r}")
    if not (isinstance(rel_tol, (int, float)) and math.isfinite(rel_tol) and rel_tol >= 0.0):
        raise TrackingArgumentError(f"{owner}: rel_tol must be a finite number >= 0, got {rel_tol!r}")
    return _gauss_seidel(A, c, r, rho, w, int(max_sweeps), float(rel_tol))


def _gauss_seidel(A, c, r, rho, w, max_sweeps: int, rel_tol: float) -> GSRResult:
    """:func:`gauss_seidel` on checked arguments (the planner checks them once)."""
    # Contiguous float64 throughout: one compiled specialisation serves every caller.
    c, r, rho, w = (np.ascontiguousarray(v, dtype=float) for v in (c, r, rho, w))
    s = np.empty_like(c)
    history = np.empty(int(max_sweeps) + 1)
    sweeps = _kernels.gauss_seidel(
        np.array([A[0, 0], A[0, 1], A[1, 1]]), c, r, rho, w, int(max_sweeps), float(rel_tol), s, history
    )
    return GSRResult(
        s=s, objective=float(history[sweeps]), sweeps=int(sweeps),
        history=tuple(history[: sweeps + 1].tolist()),
    )
