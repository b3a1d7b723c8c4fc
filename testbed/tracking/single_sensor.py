"""Exact global optimum of the one-sensor, one-step problem (Z §IV, Algorithm 2).

Problem (Z 32)–(Z 34), in coordinates relative to the predicted target:

    minimise  f(s) = tr((A + a·ssᵀ/(sᵀs) + b·JssᵀJᵀ/(sᵀs)²)⁻¹)
    s.t.      ‖s − c‖ ≤ r,   ‖s‖ ≥ ρ

with ``A`` the prior position information (other sensors' information folded in, for GSR) and
``(a, b) = (κ_d/σ_d², κ_θ/σ_θ²)``.

Method (exact, no grid). Because ``uuᵀ + vvᵀ = I`` the objective is the rational function
``f = w((T+a)w + b) / ((D+aT)w² + a b w − a w q + b q)`` of ``w = sᵀs`` and ``q = sᵀAs``
(:func:`~testbed.tracking.objective.single_sensor_trace`). By Lemma 3 the minimum lies on Θ, the
target-facing boundary (:func:`~testbed.tracking.geometry.facing_boundary`), a chain of arcs of
two circles. A continuous function on a closed arc attains its minimum at an end of the arc or
at a zero of its derivative, so the candidate set below contains the global minimiser:

- on C_r, ``s = c + r(cos α, sin α)``: ``w`` is a trigonometric polynomial of degree 1 and ``q``
  of degree 2, so ``N'·Dn − N·Dn'`` (numerator of ``df/dα``) has degree 5. With
  ``t = tan(β/2)``, β the angle from the direction towards the target (|β| ≤ π/2 on Θ), it
  becomes a real polynomial of degree 10 in t (the paper's 10th-order resultant). Its real
  roots on the arc (|t| ≤ 1) are isolated through its derivatives: between consecutive roots of
  ``p'`` the polynomial ``p`` is monotone and has at most one root, found where it changes sign
  (the paper takes all ten complex roots, the eigenvalues of the companion matrix; only real
  ones on the arc can be minimisers). Every such root is a candidate, and so is every root of
  ``p'`` on the arc (a double root blurred by rounding must not be lost, and an extra feasible
  candidate cannot make the answer worse);
- on C_ρ, ``w = ρ²`` is constant and ``f = K₁/(K₂ − (aρ² − b) q)`` is monotone in ``q``, so its
  interior critical points are the extrema of ``q = ρ² eᵀAe``: the four eigen-directions of ``A``
  (the paper's ``xy = 0`` in rotated coordinates, Z 58);
- the ends of every arc (tangent points A, B; intersections E, F) and D, G (where ties go).

When the minimum is attained on a whole arc (``λ₁ = λ₂``, or ``ρ = σ_d/σ_θ`` on C_ρ, App. J, or a
distance-only sensor whose objective depends only on direction) the ties are broken as the paper
does, towards the point on the straight path to the target (D in case I, G in case II).
Case IV (empty feasible set) moves straight away from the target by ``r`` (Z 61). A sensor that
cannot see the target (``a = b = 0``) moves to the feasible point closest to the target.

The arithmetic runs compiled (:mod:`~testbed.tracking._kernels`); :func:`solve_single_sensors`
solves many independent sensors in one call, and GSR runs its whole sweep there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _kernels
from ._checks import finite_nonnegative, finite_positive, spd2, team_arrays, vector
from .errors import TrackingArgumentError
from .geometry import FeasibleCase, closest_point_to_target, step_radius
from .models import SensorModel

__all__ = [
    "SingleSensorSolution",
    "SingleSensorSolutions",
    "solve_single_sensor",
    "solve_single_sensors",
    "next_sensing_location",
]


@dataclass(frozen=True)
class SingleSensorSolution:
    """Result of :func:`solve_single_sensor`.

    Attributes:
        s: (2,) optimal next position relative to the predicted target, m.
        objective: ``f(s)``, trace of the posterior position covariance, m².
        case: which case of Z §IV the feasible set was in.
        candidates: number of candidate points compared (for diagnostics).
    """

    s: np.ndarray
    objective: float
    case: FeasibleCase
    candidates: int


@dataclass(frozen=True)
class SingleSensorSolutions:
    """Result of :func:`solve_single_sensors`: M independent single-sensor optima.

    Attributes:
        s: (M, 2) optimal next positions relative to the predicted target, m.
        objective: (M,) ``f(s)`` of each, m².
        case: (M,) which case of Z §IV each feasible set was in (``FeasibleCase`` values).
        candidates: (M,) number of candidate points compared per sensor.
    """

    s: np.ndarray
    objective: np.ndarray
    case: np.ndarray
    candidates: np.ndarray


def _solve_arrays(A3: np.ndarray, c: np.ndarray, r: np.ndarray, rho: np.ndarray, w: np.ndarray):
    """The compiled solve of checked arrays; ``A3`` (M, 3) holds each prior's (a00, a01, a11)."""
    # Contiguous float64 throughout: one compiled specialisation serves every caller.
    A3, c, r, rho, w = (np.ascontiguousarray(v, dtype=float) for v in (A3, c, r, rho, w))
    m = c.shape[0]
    s = np.empty((m, 2))
    f = np.empty(m)
    case = np.empty(m, dtype=np.int64)
    k = np.empty(m, dtype=np.int64)
    _kernels.solve_many(A3, c, r, rho, w, s, f, case, k)
    return s, f, case, k


def solve_single_sensor(
    prior_info, c, r: float, rho: float, a: float, b: float
) -> SingleSensorSolution:
    """Global optimum of the single-sensor problem (Z 32)–(Z 34).

    Args:
        prior_info: (2, 2) prior position information ``A`` (1/m²), symmetric positive definite.
            For a lone sensor this is ``P_pp(k+1|k)⁻¹``; inside GSR it also holds the other
            sensors' information.
        c: (2,) current sensor position minus predicted target position, m.
        r: step radius, m, with ``0 ≤ r ≤ ‖c‖`` (see :func:`~testbed.tracking.geometry.step_radius`).
        rho: keep-out radius ρ > 0, m.
        a: ``κ_d/σ_d²`` (1/m²), 0 without a distance measurement.
        b: ``κ_θ/σ_θ²`` (1/rad²), 0 without a bearing measurement.

    Returns:
        The optimum relative position, its objective and the case of the feasible set.
    """
    owner = "solve_single_sensor"
    A = spd2(owner, "prior_info", prior_info)
    c = vector(owner, "c", c, 2)
    r = finite_nonnegative(owner, "r", r)
    rho = finite_positive(owner, "rho", rho)
    a = finite_nonnegative(owner, "a", a)
    b = finite_nonnegative(owner, "b", b)
    n = math.hypot(c[0], c[1])
    if r > n * (1.0 + 1e-12) + 1e-15:
        raise TrackingArgumentError(
            f"{owner}: r={r!r} exceeds ‖c‖={n!r}; use step_radius() for r = min(v_max δt, ‖c‖)"
        )
    r = min(r, n)
    s, f, case, k = _solve_arrays(
        np.array([[A[0, 0], A[0, 1], A[1, 1]]]), c[None], np.array([r]), np.array([rho]),
        np.array([[a, b]]),
    )
    return SingleSensorSolution(
        s=s[0], objective=float(f[0]), case=FeasibleCase(int(case[0])), candidates=int(k[0])
    )


def solve_single_sensors(prior_info, c, r, rho, weights) -> SingleSensorSolutions:
    """:func:`solve_single_sensor` for M independent sensors in one compiled call.

    Args:
        prior_info: (2, 2) prior information shared by all, or (M, 2, 2) one per sensor, 1/m²,
            each symmetric positive definite.
        c: (M, 2) current positions relative to the predicted target, m.
        r: (M,) or scalar step radii ``min(v_max δt, ‖c_i‖)``, m.
        rho: (M,) or scalar keep-out radii, m, > 0.
        weights: (M, 2) ``(κ_d/σ_d², κ_θ/σ_θ²)`` per sensor.

    Returns:
        Each sensor's optimum, objective and case, as :func:`solve_single_sensor` gives them.
    """
    owner = "solve_single_sensors"
    c, r, rho, w = team_arrays(owner, c, r, rho, weights)
    m = c.shape[0]
    prior = np.asarray(prior_info, dtype=float)
    if prior.shape == (2, 2):
        A = spd2(owner, "prior_info", prior)
        A3 = np.tile([A[0, 0], A[0, 1], A[1, 1]], (m, 1))
    elif prior.shape == (m, 2, 2):
        A3 = np.empty((m, 3))
        for i in range(m):
            Ai = spd2(owner, f"prior_info[{i}]", prior[i])
            A3[i] = Ai[0, 0], Ai[0, 1], Ai[1, 1]
    else:
        raise TrackingArgumentError(
            f"{owner}: prior_info must have shape (2, 2) or ({m}, 2, 2), got shape {prior.shape}"
        )
    s, f, case, k = _solve_arrays(A3, c, r, rho, w)
    return SingleSensorSolutions(s=s, objective=f, case=case, candidates=k)


def next_sensing_location(
    prior_cov_pos,
    sensor_pos,
    target_pred_pos,
    max_step: float,
    rho: float,
    sensor: SensorModel,
    visible: bool = True,
) -> np.ndarray:
    """Next sensing location of a single sensor: the exact optimum of Z §IV.

    Args:
        prior_cov_pos: (2, 2) predicted position covariance ``P_pp(k+1|k)`` of the target, m².
        sensor_pos: (2,) sensor position ``p_S(k)`` now, global frame, m.
        target_pred_pos: (2,) predicted target position ``p̂_T(k+1|k)``, global frame, m.
        max_step: ``v_max δt``, the farthest the sensor can move in one step, m, ≥ 0. The step
            radius used is ``r = min(max_step, ‖p_S(k) − p̂_T(k+1|k)‖)`` (Z 23).
        rho: minimum distance ρ to the predicted target, m, > 0.
        sensor: what the sensor measures (:class:`~testbed.tracking.models.SensorModel`).
        visible: whether the sensor will see the target; if not (``κ = 0``) it moves towards the
            predicted target within the constraints (Z Remark 2).

    Returns:
        (2,) next position ``p_S(k+1)`` in the global frame, m.
    """
    owner = "next_sensing_location"
    P = spd2(owner, "prior_cov_pos", prior_cov_pos)
    p = vector(owner, "sensor_pos", sensor_pos, 2)
    t = vector(owner, "target_pred_pos", target_pred_pos, 2)
    max_step = finite_nonnegative(owner, "max_step", max_step)
    rho = finite_positive(owner, "rho", rho)
    if not isinstance(sensor, SensorModel):
        raise TrackingArgumentError(
            f"{owner}: sensor must be a SensorModel, got {type(sensor).__name__}"
        )
    c = p - t
    r = step_radius(math.hypot(c[0], c[1]), max_step)
    if not visible:
        return t + closest_point_to_target(c, r, rho)
    a, b = sensor.info_weights
    return t + solve_single_sensor(np.linalg.inv(P), c, r, rho, a, b).s
