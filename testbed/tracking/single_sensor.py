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
  of degree 2, so ``N'·Dn − N·Dn'`` (numerator of ``df/dα``) has degree 5. In ``z = e^{iα}`` it is
  a degree-10 polynomial (the paper's 10th-order resultant); its roots are the eigenvalues of its
  companion matrix (``numpy.roots``). Every root's angle that falls on the arc is a candidate
  (angles of roots off the unit circle are harmless extra feasible candidates);
- on C_ρ, ``w = ρ²`` is constant and ``f = K₁/(K₂ − (aρ² − b) q)`` is monotone in ``q``, so its
  interior critical points are the extrema of ``q = ρ² eᵀAe``: the four eigen-directions of ``A``
  (the paper's ``xy = 0`` in rotated coordinates, Z 58);
- the ends of every arc (tangent points A, B; intersections E, F) and their middles (D, G).

When the minimum is attained on a whole arc (``λ₁ = λ₂``, or ``ρ = σ_d/σ_θ`` on C_ρ, App. J, or a
distance-only sensor whose objective depends only on direction) the ties are broken as the paper
does: closest to the target first (D in case I), then least motion (G in case II).
Case IV (empty feasible set) moves straight away from the target by ``r`` (Z 61). A sensor that
cannot see the target (``a = b = 0``) moves to the feasible point closest to the target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import finite_nonnegative, finite_positive, spd2, vector
from .errors import TrackingArgumentError
from .geometry import (
    Arc,
    FeasibleCase,
    case_iv_point,
    classify,
    closest_point_to_target,
    facing_boundary,
    step_radius,
)
from .models import SensorModel
from .objective import single_sensor_trace

__all__ = [
    "SingleSensorSolution",
    "solve_single_sensor",
    "next_sensing_location",
]

# Relative tolerance under which two objective values count as a tie (App. J degenerate cases).
_TIE_REL = 1e-9
_K = np.arange(-2, 3)  # Laurent exponents of a degree-2 trigonometric polynomial
_K3 = np.arange(-3, 4)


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
class _Prepared:
    """Geometry of one sensor's step, independent of the prior information (reused by GSR)."""

    c: np.ndarray
    r: float
    rho: float
    case: FeasibleCase
    step_arcs: tuple[Arc, ...]
    keepout_arc: Arc | None
    fixed: np.ndarray  # (k, 2) arc ends and middles
    # Laurent coefficients (exponents −1..1, padded to −2..2) of w(α) on C_r.
    w_coef: np.ndarray


def _prepare(c: np.ndarray, r: float, rho: float) -> _Prepared:
    n = math.hypot(c[0], c[1])
    case = classify(n, r, rho)
    arcs = facing_boundary(c, r, rho)
    step_arcs = tuple(a for a in arcs if a.on_step_circle and a.length > 0.0)
    keepout = next((a for a in arcs if not a.on_step_circle), None)
    if arcs:
        fixed = np.vstack([arc.point(np.array([0.0, 0.5, 1.0])) for arc in arcs])
    else:
        fixed = np.empty((0, 2))
    w1 = r * complex(c[0], -c[1])
    w_coef = np.array([0.0, w1.conjugate(), n * n + r * r, w1, 0.0], dtype=complex)
    return _Prepared(c, r, rho, case, step_arcs, keepout, fixed, w_coef)


def _step_circle_critical_angles(prep: _Prepared, A: np.ndarray, a: float, b: float) -> np.ndarray:
    """Angles α of the zeros of df/dα on C_r: roots of a degree-10 polynomial in e^{iα}."""
    c, r = prep.c, prep.r
    T = A[0, 0] + A[1, 1]
    D = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    g = A @ c
    q1 = r * complex(g[0], -g[1])
    q2 = 0.25 * r * r * complex(A[0, 0] - A[1, 1], -2.0 * A[0, 1])
    q0 = float(c @ g) + 0.5 * r * r * T
    q = np.array([q2.conjugate(), q1.conjugate(), q0, q1, q2])
    w = prep.w_coef
    ww = np.convolve(w, w)[2:7]  # degree 2 (w has degree 1): keep exponents −2..2
    num = (T + a) * ww + b * w  # exponents −2..2
    den = np.zeros(7, dtype=complex)  # exponents −3..3
    den[1:6] += (D + a * T) * ww + a * b * w + b * q
    den -= a * np.convolve(w[1:4], q)
    dnum = 1j * _K * num
    dden = 1j * _K3 * den
    crit = np.convolve(dnum, den) - np.convolve(num, dden)  # exponents −5..5
    if not np.any(crit):
        return np.empty(0)
    roots = np.roots(crit[::-1])
    return np.angle(roots)


def _keepout_critical_angles(A: np.ndarray) -> np.ndarray:
    """Angles where ``eᵀAe`` is extremal: the eigen-directions of A and their opposites."""
    base = 0.5 * math.atan2(2.0 * A[0, 1], A[0, 0] - A[1, 1])
    return base + 0.5 * math.pi * np.arange(4)


def _pick(cands: np.ndarray, f: np.ndarray, c: np.ndarray) -> int:
    """Index of the best candidate, ties broken towards the target, then towards C."""
    fmin = f.min()
    tie = np.flatnonzero(f <= fmin + _TIE_REL * abs(fmin))
    if tie.size == 1:
        return int(tie[0])
    dist = np.linalg.norm(cands[tie], axis=1)
    near = tie[dist <= dist.min() * (1.0 + _TIE_REL) + 1e-12]
    if near.size == 1:
        return int(near[0])
    move = np.linalg.norm(cands[near] - c, axis=1)
    return int(near[np.argmin(move)])


def _solve_prepared(
    prep: _Prepared, A: np.ndarray, a: float, b: float
) -> tuple[np.ndarray, float, int]:
    """Optimum ``(s, f(s), number of candidates)`` for one prepared geometry and prior ``A``."""
    if prep.case is FeasibleCase.IV:
        s = case_iv_point(prep.c, prep.r)
        return s, _objective_at(A, a, b, s), 1
    if a == 0.0 and b == 0.0:
        s = prep.c * (max(math.hypot(*prep.c) - prep.r, prep.rho) / math.hypot(*prep.c))
        return s, _objective_at(A, a, b, s), 1
    parts = [prep.fixed]
    if prep.step_arcs:
        angles = _step_circle_critical_angles(prep, A, a, b)
        if angles.size:
            for arc in prep.step_arcs:
                on = angles[arc.contains_angle(angles)]
                if on.size:
                    parts.append(arc.at_angle(on))
    if prep.keepout_arc is not None:
        angles = _keepout_critical_angles(A)
        on = angles[prep.keepout_arc.contains_angle(angles)]
        if on.size:
            parts.append(prep.keepout_arc.at_angle(on))
    cands = np.vstack(parts) if len(parts) > 1 else parts[0]
    f = single_sensor_trace(A, a, b, cands)
    best = _pick(cands, f, prep.c)
    return cands[best].copy(), float(f[best]), cands.shape[0]


def _objective_at(A: np.ndarray, a: float, b: float, s: np.ndarray) -> float:
    if float(s @ s) == 0.0:
        return float(np.trace(np.linalg.inv(A)))  # on the target: treated as no measurement
    return float(single_sensor_trace(A, a, b, s[None, :])[0])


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
    prep = _prepare(c, r, rho)
    s, f, k = _solve_prepared(prep, A, a, b)
    return SingleSensorSolution(s=s, objective=f, case=prep.case, candidates=k)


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
