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
  becomes a real polynomial of degree 10 in t (the paper's 10th-order resultant); its roots are
  the eigenvalues of its companion matrix (LAPACK ``dgeev``). Every real root on the arc is a
  candidate; the real parts of complex roots are kept as well (a double root perturbed off the
  real axis must not be lost, and an extra feasible candidate cannot make the answer worse);
- on C_ρ, ``w = ρ²`` is constant and ``f = K₁/(K₂ − (aρ² − b) q)`` is monotone in ``q``, so its
  interior critical points are the extrema of ``q = ρ² eᵀAe``: the four eigen-directions of ``A``
  (the paper's ``xy = 0`` in rotated coordinates, Z 58);
- the ends of every arc (tangent points A, B; intersections E, F) and D, G (where ties go).

When the minimum is attained on a whole arc (``λ₁ = λ₂``, or ``ρ = σ_d/σ_θ`` on C_ρ, App. J, or a
distance-only sensor whose objective depends only on direction) the ties are broken as the paper
does, towards the point on the straight path to the target (D in case I, G in case II).
Case IV (empty feasible set) moves straight away from the target by ``r`` (Z 61). A sensor that
cannot see the target (``a = b = 0``) moves to the feasible point closest to the target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgeev as _dgeev

from ._checks import finite_nonnegative, finite_positive, spd2, vector
from .errors import TrackingArgumentError
from .geometry import (
    FeasibleCase,
    case_iv_point,
    classify,
    closest_point_to_target,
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
    fixed_x: np.ndarray  # arc ends and middles (A, B, D, E, F, G, …), x and y, m
    fixed_y: np.ndarray
    has_step_arc: bool  # whether Θ has a part on C_r
    # On C_r, β is the angle seen from C measured from the direction towards O, and
    # t = tan(β/2); the arcs of Θ on C_r are t_lo ≤ |t| ≤ t_hi.
    t_lo: float
    t_hi: float
    n: float  # ‖c‖
    cos_phi: float  # direction of c
    sin_phi: float
    has_keepout_arc: bool  # whether Θ has a part on C_ρ (then its half-width is ω about c)
    cos_omega: float


def _prepare(c: np.ndarray, r: float, rho: float) -> _Prepared:
    """Closed-form geometry of Θ (same arcs as :func:`facing_boundary`, without the objects)."""
    n = math.hypot(c[0], c[1])
    case = classify(n, r, rho)
    cs, sn = (c[0] / n, c[1] / n) if n > 0.0 else (1.0, 0.0)
    t_lo = t_hi = 0.0
    cos_omega = 1.0
    xs: list[float] = []
    ys: list[float] = []

    def on_step(beta: float) -> None:
        # Point of C_r at angle β from the direction m = −ĉ (towards O), seen from C.
        cb, sb = math.cos(beta), math.sin(beta)
        xs.append(c[0] + r * (-cb * cs + sb * sn))
        ys.append(c[1] + r * (-cb * sn - sb * cs))

    if case is FeasibleCase.I:
        beta = math.acos(min(1.0, r / n)) if n > 0.0 else 0.0
        t_hi = math.tan(beta / 2.0)
        for angle in (-beta, 0.0, beta):  # A, D, B
            on_step(angle)
    elif case in (FeasibleCase.II, FeasibleCase.III):
        cos_omega = max(-1.0, min(1.0, (rho * rho + n * n - r * r) / (2.0 * rho * n)))
        so = math.sqrt(max(0.0, 1.0 - cos_omega * cos_omega))
        for sgn in (-1.0, 0.0, 1.0):  # E, G, F
            cw, sw = (cos_omega, sgn * so) if sgn else (1.0, 0.0)
            xs.append(rho * (cw * cs - sw * sn))
            ys.append(rho * (cw * sn + sw * cs))
        if case is FeasibleCase.III:
            beta = math.acos(min(1.0, r / n))
            beta_e = _beta_e(n, r, rho)
            if beta > beta_e:
                t_lo, t_hi = math.tan(beta_e / 2.0), math.tan(beta / 2.0)
                for angle in (-beta, beta):  # A, B (E, F are already in)
                    on_step(angle)
    return _Prepared(
        c=c,
        r=r,
        rho=rho,
        case=case,
        fixed_x=np.array(xs),
        fixed_y=np.array(ys),
        has_step_arc=t_hi > 0.0 and r > 0.0,
        t_lo=t_lo,
        t_hi=t_hi,
        n=n,
        cos_phi=cs,
        sin_phi=sn,
        has_keepout_arc=case in (FeasibleCase.II, FeasibleCase.III),
        cos_omega=cos_omega,
    )


def _beta_e(n: float, r: float, rho: float) -> float:
    """Angle at C between the directions to O and to E (law of cosines in triangle OCE)."""
    return math.acos(max(-1.0, min(1.0, (n * n + r * r - rho * rho) / (2.0 * n * r))))


def _conv(p: list[complex], q: list[complex]) -> list[complex]:
    # Pure-Python convolution: for these 3–7 term polynomials it beats numpy's call overhead.
    out = [0j] * (len(p) + len(q) - 1)
    for i, pi in enumerate(p):
        if pi:
            for j, qj in enumerate(q):
                out[i + j] += pi * qj
    return out


def _step_circle_critical_t(prep: _Prepared, A: np.ndarray, a: float, b: float) -> np.ndarray:
    """``t = tan(β/2)`` of the zeros of df/dβ on C_r: real roots of a degree-10 polynomial.

    Works in a frame turned so that ``c = (‖c‖, 0)``; there ``w`` and ``q`` on C_r are
    trigonometric polynomials of degree 1 and 2 in the angle α' = π + β, and their Laurent
    coefficients in ``z = e^{iα'}`` give those of ``num`` and ``den`` (degrees 2 and 3). The
    numerator of df/dα', ``num'·den − num·den'`` (degree 5), is mapped by one fixed matrix to
    ``(1 + t²)⁵`` times itself as a real polynomial in t. Its real roots come from the
    eigenvalues of the companion matrix, each also polished by a Newton step (roots crowd
    together, and lose accuracy, near the tangent points).
    """
    n, cs, sn = prep.n, prep.cos_phi, prep.sin_phi
    r = prep.r
    a00, a01, a11 = float(A[0, 0]), float(A[0, 1]), float(A[1, 1])
    T = a00 + a11
    D = a00 * a11 - a01 * a01
    # A in the turned frame (only the entries that appear below).
    b00 = cs * cs * a00 + 2.0 * cs * sn * a01 + sn * sn * a11
    b01 = cs * sn * (a11 - a00) + (cs * cs - sn * sn) * a01
    q1 = r * n * complex(b00, -b01)
    q2 = 0.25 * r * r * complex(2.0 * b00 - T, -2.0 * b01)
    q = [q2.conjugate(), q1.conjugate(), complex(n * n * b00 + 0.5 * r * r * T), q1, q2]
    w1 = r * n
    w0 = n * n + r * r
    ww = [w1 * w1, 2.0 * w0 * w1, w0 * w0 + 2.0 * w1 * w1, 2.0 * w0 * w1, w1 * w1]  # −2..2
    ta, dat, ab = T + a, D + a * T, a * b
    num = np.array(
        [ta * ww[0], ta * ww[1] + b * w1, ta * ww[2] + b * w0, ta * ww[3] + b * w1, ta * ww[4]],
        dtype=complex,
    )
    wq = _conv([w1, w0, w1], q)  # exponents −3..3
    den = np.array(
        [
            -a * wq[0],
            dat * ww[0] + b * q[0] - a * wq[1],
            dat * ww[1] + b * q[1] + ab * w1 - a * wq[2],
            dat * ww[2] + b * q[2] + ab * w0 - a * wq[3],
            dat * ww[3] + b * q[3] + ab * w1 - a * wq[4],
            dat * ww[4] + b * q[4] - a * wq[5],
            -a * wq[6],
        ]
    )
    poly = (np.outer(num, den).ravel() @ _CRIT_TO_T).real  # ascending powers of t
    scale = np.abs(poly).max()
    if scale == 0.0:
        return np.empty(0)  # f constant on C_r: only the fixed candidates matter
    deg = 10
    while abs(poly[deg]) <= 1e-13 * scale:
        deg -= 1  # a vanishing top degree only moves roots to t = ∞ (β = π, off the arcs)
    if deg == 0:
        return np.empty(0)
    comp = _COMPANION[deg].copy()
    comp[0, :] = poly[deg - 1 :: -1] / -poly[deg]
    wr = _dgeev(comp, compute_vl=0, compute_vr=0)[0]
    # Real parts of all roots are kept: a spurious one is only one more feasible candidate,
    # while a real double root perturbed into a complex pair must not be lost.
    t = wr[np.abs(wr) <= prep.t_hi + 0.05]
    if t.size == 0:
        return t
    # One Newton step; the raw roots are kept too, so a step that goes astray costs nothing.
    powers = t[:, None] ** _POW[: deg + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        polished = t - (powers @ poly[: deg + 1]) / (
            powers[:, :deg] @ (poly[1 : deg + 1] * _POW[1 : deg + 1])
        )
    polished = polished[np.isfinite(polished)]
    return np.concatenate([t, polished])


def _crit_to_t_matrix() -> np.ndarray:
    """(35, 11): ``outer(num, den).ravel()`` ↦ ascending t-coefficients of (1 + t²)⁵·crit.

    ``crit = num'·den − num·den'`` has, for the term ``num_j den_k`` (exponents j−2, k−3), the
    coefficient ``i((j−2) − (k−3))`` at exponent ``j + k − 5``. Then α' = π + β multiplies
    exponent m by (−1)^m, and ``e^{iβ} = (1 + it)/(1 − it)`` turns ``e^{imβ}(1 + t²)⁵`` into
    ``(1 + it)^(5+m) (1 − it)^(5−m)``.
    """
    plus = np.polynomial.Polynomial([1.0, 1j])
    minus = np.polynomial.Polynomial([1.0, -1j])
    tan_half = np.zeros((11, 11), dtype=complex)  # column m+5: polynomial of exponent m
    for m in range(-5, 6):
        coef = (plus ** (5 + m) * minus ** (5 - m)).coef
        tan_half[: coef.size, m + 5] = coef * (-1.0) ** m
    out = np.zeros((5, 7, 11), dtype=complex)
    for j in range(5):
        for k in range(7):
            m = (j - 2) + (k - 3)
            out[j, k] = 1j * ((j - 2) - (k - 3)) * tan_half[:, m + 5]
    return out.reshape(35, 11)


_CRIT_TO_T = _crit_to_t_matrix()
_POW = np.arange(11.0)
# Companion matrices with their sub-diagonal of ones, per degree; row 0 is filled per solve.
_COMPANION = {d: np.eye(d, k=-1) for d in range(1, 11)}
# Slack, in t = tan(β/2) and in cos ω, for deciding that a critical point lies on an arc.
_ARC_TOL = 1e-9


def _keepout_critical_angles(A: np.ndarray) -> np.ndarray:
    """Angles where ``eᵀAe`` is extremal: the eigen-directions of A and their opposites."""
    base = 0.5 * math.atan2(2.0 * A[0, 1], A[0, 0] - A[1, 1])
    return base + 0.5 * math.pi * np.arange(4)


def _trace_at(A: np.ndarray, a: float, b: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:func:`single_sensor_trace` unrolled on coordinate arrays (the solver's inner loop)."""
    a00, a01, a11 = A[0, 0], A[0, 1], A[1, 1]
    T = a00 + a11
    D = a00 * a11 - a01 * a01
    w = x * x + y * y
    q = a00 * x * x + 2.0 * a01 * x * y + a11 * y * y
    return w * ((T + a) * w + b) / (((D + a * T) * w + a * b - a * q) * w + b * q)


def _pick(x: np.ndarray, y: np.ndarray, f: np.ndarray, c: np.ndarray) -> int:
    """Index of the best candidate; ties go to the point nearest the straight path to the target.

    Among candidates within ``_TIE_REL`` of the best value, the one minimising
    ``‖s‖ + ‖s − c‖`` wins: that sum is ``‖c‖`` exactly on the segment from the sensor to the
    target and larger elsewhere, so it selects D when the tie is along C_r (case I, App. H) and G
    when it is along C_ρ (case II, App. J), as the paper does.
    """
    best = int(f.argmin())
    fmin = f[best]
    near = f <= fmin + _TIE_REL * abs(fmin)
    if np.count_nonzero(near) == 1:
        return best
    tie = np.flatnonzero(near)
    score = np.hypot(x[tie], y[tie]) + np.hypot(x[tie] - c[0], y[tie] - c[1])
    return int(tie[np.argmin(score)])


def _solve_prepared(
    prep: _Prepared, A: np.ndarray, a: float, b: float
) -> tuple[np.ndarray, float, int]:
    """Optimum ``(s, f(s), number of candidates)`` for one prepared geometry and prior ``A``."""
    c = prep.c
    if prep.case is FeasibleCase.IV:
        s = case_iv_point(c, prep.r)
        return s, _objective_at(A, a, b, s), 1
    if a == 0.0 and b == 0.0:
        n = math.hypot(c[0], c[1])
        s = c * (max(n - prep.r, prep.rho) / n)
        return s, _objective_at(A, a, b, s), 1
    xs, ys = [prep.fixed_x], [prep.fixed_y]
    if prep.has_step_arc:
        t = _step_circle_critical_t(prep, A, a, b)
        if t.size:
            at = np.abs(t)
            t = t[(at >= prep.t_lo - _ARC_TOL) & (at <= prep.t_hi + _ARC_TOL)]
        if t.size:
            # s = c + r(cos β·m + sin β·Jm), m = −c/‖c‖, in rational form of t.
            n = math.hypot(c[0], c[1])
            m0, m1 = -c[0] / n, -c[1] / n
            den = 1.0 + t * t
            cb, sb = (1.0 - t * t) / den, 2.0 * t / den
            xs.append(c[0] + prep.r * (cb * m0 - sb * m1))
            ys.append(c[1] + prep.r * (cb * m1 + sb * m0))
    if prep.has_keepout_arc:
        ang = _keepout_critical_angles(A)
        ex, ey = np.cos(ang), np.sin(ang)
        n = math.hypot(c[0], c[1])
        on = (ex * c[0] + ey * c[1]) >= n * (prep.cos_omega - _ARC_TOL)
        if np.any(on):
            xs.append(prep.rho * ex[on])
            ys.append(prep.rho * ey[on])
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    f = _trace_at(A, a, b, x, y)
    best = _pick(x, y, f, c)
    return np.array([x[best], y[best]]), float(f[best]), x.size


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
