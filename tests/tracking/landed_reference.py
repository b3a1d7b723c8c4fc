"""The tracking code as it was before issue 33, kept verbatim as the reference of the tests.

The single-sensor solver (its critical points on C_r from the eigenvalues of a companion
matrix), Algorithm 1's sweep, GBES's outer sums, GDC's gradient and projection, RM's walk along
the boundary, and the stacked EKF update through filterpy's 2M × 2M innovation covariance: the compiled and information-form code that replaced
them is tested against these on random instances (test_tracking_landed_reference.py). The
argument checks are the library's own; nothing here is used by the library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from scipy.linalg.lapack import dgeev as _dgeev

from testbed.tracking._checks import finite_positive, vector
from testbed.tracking.errors import TrackingArgumentError
from testbed.tracking.geometry import (
    FeasibleCase,
    _check_geometry,
    _clip_acos,
    boundary_grid,
    facing_boundary,
    case_iv_point,
    classify,
    closest_point_to_target,
    is_feasible,
)
from testbed.tracking.gsr import check_team
from testbed.tracking.models import measure, measurement_jacobian, measurement_noise, wrap_angle
from testbed.tracking.objective import single_sensor_trace, trace_of_inverse

_TIE_REL = 1e-9
GBES_MAX_COMBINATIONS = 5_000_000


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


def solve(A, c, r, rho, a, b):
    """The landed ``solve_single_sensor`` without its checks: ``(s, f(s), case)``."""
    c = np.asarray(c, dtype=float)
    r = min(float(r), math.hypot(c[0], c[1]))
    prep = _prepare(c, r, float(rho))
    s, f, _ = _solve_prepared(prep, np.asarray(A, dtype=float), float(a), float(b))
    return s, f, prep.case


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


def gauss_seidel(A, c, r, rho, w, max_sweeps: int = 4, rel_tol: float = 0.01):
    """The landed Algorithm 1 loop: ``(s, objective, sweeps, history)``."""
    c = np.asarray(c, dtype=float)
    m = c.shape[0]
    r = np.broadcast_to(np.asarray(r, dtype=float), (m,))
    rho = np.broadcast_to(np.asarray(rho, dtype=float), (m,))
    w = np.asarray(w, dtype=float)
    preps = [_prepare(c[i], float(r[i]), float(rho[i])) for i in range(m)]
    a_list = w[:, 0].tolist()
    b_list = w[:, 1].tolist()
    s = c.copy()
    infos = [sensor_info_2x2(s[i, 0], s[i, 1], a_list[i], b_list[i]) for i in range(m)]
    f_prev = trace_of_inverse(A + np.sum(infos, axis=0))
    history = [f_prev]
    sweeps = 0
    for sweeps in range(1, int(max_sweeps) + 1):
        # Re-summed each sweep so that the running total cannot drift.
        total = A + np.sum(infos, axis=0)
        for i in range(m):
            folded = total - infos[i]
            si, _, _ = _solve_prepared(preps[i], folded, a_list[i], b_list[i])
            s[i] = si
            infos[i] = sensor_info_2x2(si[0], si[1], a_list[i], b_list[i])
            total = folded + infos[i]
        f_new = trace_of_inverse(A + np.sum(infos, axis=0))
        history.append(f_new)
        converged = abs(f_prev - f_new) < rel_tol * abs(f_prev)
        f_prev = f_new
        if converged:
            break
    return s, float(f_prev), sweeps, tuple(history)


def _intersections(c: np.ndarray, n: float, r: float, rho: float) -> list[np.ndarray]:
    if r == 0.0 or not (abs(n - r) <= rho <= n + r):
        return []
    phi_c = math.atan2(c[1], c[0])
    omega = _clip_acos((rho * rho + n * n - r * r) / (2.0 * rho * n))
    return [
        rho * np.array([math.cos(phi_c - omega), math.sin(phi_c - omega)]),
        rho * np.array([math.cos(phi_c + omega), math.sin(phi_c + omega)]),
    ]


def project_to_feasible(p, c, r: float, rho: float) -> np.ndarray:
    """The feasible point nearest to ``p`` (Euclidean), used by the projected gradient baseline.

    The set is not convex, so the projection is found among the few points where it can be:
    ``p`` itself, the radial projections onto C_r and C_ρ, and the corners E, F. In case IV the
    case-IV point is returned.
    """
    p = vector("project_to_feasible", "p", p, 2)
    c, r, rho = _check_geometry("project_to_feasible", c, r, rho)
    n = math.hypot(c[0], c[1])
    if classify(n, r, rho) is FeasibleCase.IV:
        return case_iv_point(c, r)
    if is_feasible(p, c, r, rho, tol_m=0.0):
        return p.copy()
    unit_c = c / n
    cands = list(_intersections(c, n, r, rho))
    d = p - c
    dn = math.hypot(d[0], d[1])
    cands.append(c + r * (d / dn if dn > 0.0 else unit_c))
    pn = math.hypot(p[0], p[1])
    cands.append(rho * (p / pn if pn > 0.0 else unit_c))
    cands.append(c * (max(n - r, rho) / n))  # always feasible: guarantees a non-empty choice
    cands = np.array(cands)
    ok = is_feasible(cands, c, r, rho)
    cands = cands[ok]
    return cands[np.argmin(np.linalg.norm(cands - p, axis=1))].copy()


def _fixed_choice(c: np.ndarray, r: float, rho: float, a: float, b: float) -> np.ndarray | None:
    """The forced move of a sensor that has no choice to make, else ``None``."""
    n = math.hypot(c[0], c[1])
    if classify(n, r, rho) is FeasibleCase.IV:
        return case_iv_point(c, r)
    if a == 0.0 and b == 0.0:
        return closest_point_to_target(c, r, rho)
    return None


def _info_stack(pts: np.ndarray, a: float, b: float) -> np.ndarray:
    """Information of one sensor at each of ``pts`` (K, 2) → (K, 2, 2)."""
    x, y = pts[:, 0], pts[:, 1]
    w = x * x + y * y
    ka = a / w
    kb = b / (w * w)
    out = np.empty((pts.shape[0], 2, 2))
    out[:, 0, 0] = ka * x * x + kb * y * y
    out[:, 1, 1] = ka * y * y + kb * x * x
    out[:, 0, 1] = out[:, 1, 0] = (ka - kb) * x * y
    return out


def gbes(prior_info, c, r, rho, weights, n_cells: int = 24) -> np.ndarray:
    """Grid-based exhaustive search over every combination of the sensors' boundary grids.

    Args:
        prior_info: (2, 2) prior position information, 1/m².
        c: (M, 2) current positions relative to the predicted target, m.
        r, rho: (M,) or scalar step and keep-out radii, m.
        weights: (M, 2) ``(κ_d/σ_d², κ_θ/σ_θ²)``.
        n_cells: equal-length arcs per sensor (the paper: 24), giving ``n_cells + 1`` points.

    Returns:
        (M, 2) best combination found, relative to the predicted target, m.
    """
    owner = "gbes"
    A, c, r, rho, w = check_team(owner, prior_info, c, r, rho, weights)
    if isinstance(n_cells, bool) or not isinstance(n_cells, (int, np.integer)) or n_cells < 1:
        raise TrackingArgumentError(f"{owner}: n_cells must be an int >= 1, got {n_cells!r}")
    grids = []
    for i in range(c.shape[0]):
        fixed = _fixed_choice(c[i], r[i], rho[i], w[i, 0], w[i, 1])
        if fixed is not None:
            grids.append(fixed[None, :])
        else:
            grids.append(boundary_grid(facing_boundary(c[i], r[i], rho[i]), int(n_cells)))
    combos = math.prod(g.shape[0] for g in grids)
    if combos > GBES_MAX_COMBINATIONS:
        raise TrackingArgumentError(
            f"{owner}: {combos} grid combinations for {c.shape[0]} sensors exceed "
            f"GBES_MAX_COMBINATIONS={GBES_MAX_COMBINATIONS}; GBES is exponential in M"
        )
    total = A.reshape((1, 2, 2))
    for i, grid in enumerate(grids):
        info = _info_stack(grid, w[i, 0], w[i, 1]) if np.any(w[i]) else np.zeros((len(grid), 2, 2))
        # Outer sum: the combination axis grows by a factor len(grid) per sensor.
        total = (total[:, None] + info[None, :]).reshape((-1, 2, 2))
    best = int(np.argmin(trace_of_inverse(total)))
    idx = np.unravel_index(best, [g.shape[0] for g in grids])
    return np.array([grids[i][k] for i, k in enumerate(idx)])


def _objective_gradient(A: np.ndarray, s: np.ndarray, w: np.ndarray) -> np.ndarray:
    """∂ tr(I⁻¹)/∂s_i for every sensor, (M, 2), m.

    With the other sensors folded into ``A_i = I − info_i``, the objective is the rational
    function of ``w = sᵀs`` and ``q = sᵀA_i s`` of :func:`single_sensor_trace`, so
    ``∂f/∂s = 2 f_w s + 2 f_q A_i s``.
    """
    infos = np.array([sensor_info_2x2(x, y, a, b) for (x, y), (a, b) in zip(s, w)])
    total = A + infos.sum(axis=0)
    grad = np.zeros_like(s)
    for i in range(s.shape[0]):
        a, b = w[i]
        if a == 0.0 and b == 0.0:
            continue
        Ai = total - infos[i]
        T = Ai[0, 0] + Ai[1, 1]
        D = Ai[0, 0] * Ai[1, 1] - Ai[0, 1] * Ai[1, 0]
        si = s[i]
        As = Ai @ si
        ww = float(si @ si)
        q = float(si @ As)
        num = ww * ((T + a) * ww + b)
        den = ((D + a * T) * ww + a * b - a * q) * ww + b * q
        num_w = 2.0 * (T + a) * ww + b
        den_w = 2.0 * (D + a * T) * ww + a * b - a * q
        den_q = b - a * ww
        f_w = (num_w * den - num * den_w) / (den * den)
        f_q = -num * den_q / (den * den)
        grad[i] = 2.0 * f_w * si + 2.0 * f_q * As
    return grad


def gdc(
    prior_info,
    c,
    r,
    rho,
    weights,
    step: float = 50.0,
    iterations: int = 10,
) -> np.ndarray:
    """Projected steepest descent with a constant step (the paper's GDC baseline).

    Starts from every sensor staying (projected onto its feasible set) and repeats
    ``s ← Π(s − step·∇f)`` ``iterations`` times or until no sensor moves more than 1 µm.

    Args:
        step: constant step size (m per (m²/m) of gradient; the paper: 50).
        iterations: maximum number of descent steps.

    Other arguments as :func:`gbes`. Returns (M, 2) relative next positions, m.
    """
    owner = "gdc"
    A, c, r, rho, w = check_team(owner, prior_info, c, r, rho, weights)
    step = finite_positive(owner, "step", step)
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 1:
        raise TrackingArgumentError(f"{owner}: iterations must be an int >= 1, got {iterations!r}")
    m = c.shape[0]
    fixed = [_fixed_choice(c[i], r[i], rho[i], w[i, 0], w[i, 1]) for i in range(m)]
    s = np.array(
        [fixed[i] if fixed[i] is not None else project_to_feasible(c[i], c[i], r[i], rho[i]) for i in range(m)]
    )
    for _ in range(int(iterations)):
        grad = _objective_gradient(A, s, w)
        new = s.copy()
        for i in range(m):
            if fixed[i] is None:
                new[i] = project_to_feasible(s[i] - step * grad[i], c[i], r[i], rho[i])
        moved = float(np.max(np.hypot(*(new - s).T)))
        s = new
        if moved < 1e-6:
            break
    return s


def _chain_points(arcs: tuple[Arc, ...], distances: np.ndarray) -> np.ndarray:
    lengths = np.array([arc.length for arc in arcs])
    bounds = np.concatenate([[0.0], np.cumsum(lengths)])
    out = np.empty((distances.size, 2))
    for k, dist in enumerate(distances):
        i = int(np.clip(np.searchsorted(bounds, dist, side="right") - 1, 0, len(arcs) - 1))
        frac = 0.0 if lengths[i] == 0.0 else min(1.0, (dist - bounds[i]) / lengths[i])
        out[k] = arcs[i].point(frac)
    return out


def random_boundary_point(arcs: tuple[Arc, ...], rng: np.random.Generator) -> np.ndarray:
    """A point of Θ drawn uniformly by arc length (the random-motion baseline), (2,)."""
    if not isinstance(rng, np.random.Generator):
        raise TrackingArgumentError(
            f"random_boundary_point: rng must be a numpy.random.Generator, got {type(rng).__name__}"
        )
    if not arcs:
        raise TrackingArgumentError("random_boundary_point: the boundary is empty (case IV)")
    total = sum(arc.length for arc in arcs)
    return _chain_points(arcs, np.array([rng.uniform(0.0, total)]))[0]


def random_motion(c, r, rho, rng: np.random.Generator, weights=None) -> np.ndarray:
    """Each sensor moves to a uniformly random point of its boundary Θ (the paper's RM).

    Args:
        c: (M, 2) current positions relative to the predicted target, m.
        r, rho: (M,) or scalar step and keep-out radii, m.
        rng: the random source.
        weights: optional (M, 2) information weights; a sensor with ``(0, 0)`` closes in on the
            prediction instead.

    Returns:
        (M, 2) relative next positions, m.
    """
    owner = "random_motion"
    if not isinstance(rng, np.random.Generator):
        raise TrackingArgumentError(
            f"{owner}: rng must be a numpy.random.Generator, got {type(rng).__name__}"
        )
    cc = np.asarray(c, dtype=float)
    m = cc.shape[0] if cc.ndim == 2 else 0
    if weights is None:
        weights = np.ones((m, 2))
    _, c, r, rho, w = check_team(owner, np.eye(2), c, r, rho, weights)
    out = np.empty_like(c)
    for i in range(c.shape[0]):
        fixed = _fixed_choice(c[i], r[i], rho[i], w[i, 0], w[i, 1])
        out[i] = fixed if fixed is not None else random_boundary_point(
            facing_boundary(c[i], r[i], rho[i]), rng
        )
    return out


def ekf_batch_update(x, P, observations):
    """The landed ``TargetEKF.update``: the stacked EKF update through filterpy, ``(x⁺, P⁺)``."""
    kf = ExtendedKalmanFilter(dim_x=4, dim_z=1)
    kf.x = np.asarray(x, dtype=float).copy()
    kf.P = np.asarray(P, dtype=float).copy()
    z = np.concatenate([obs.z for obs in observations])
    is_bearing = np.concatenate(
        [
            [False] * int(obs.sensor.has_distance) + [True] * int(obs.sensor.has_bearing)
            for obs in observations
        ]
    )
    blocks = [measurement_noise(obs.sensor) for obs in observations]
    R = np.zeros((z.size, z.size))
    start = 0
    for block in blocks:
        n = block.shape[0]
        R[start : start + n, start : start + n] = block
        start += n

    def hx(x):
        return np.concatenate([measure(o.sensor, o.sensor_pose, x) for o in observations])

    def jac(x):
        return np.vstack(
            [measurement_jacobian(o.sensor, o.sensor_pose, x) for o in observations]
        )

    def residual(a, b):
        y = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
        y[is_bearing] = wrap_angle(y[is_bearing])
        return y

    kf.update(z, jac, hx, R=R, residual=residual)
    kf.P = 0.5 * (kf.P + kf.P.T)
    return kf.x, kf.P
