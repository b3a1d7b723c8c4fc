"""Compiled kernels of the exact single-sensor optimum and of the Gauss–Seidel sweep (private).

The maths is :mod:`~testbed.tracking.single_sensor`'s (its docstring derives it); this module only
runs it in machine code. A GSR step for M sensors is about 2M single-sensor solves of a few hundred
floating-point operations each, so written with numpy every solve was dominated by the calls
around its arithmetic (about 0.3 ms each): compiled, a whole step is one call.

Everything is relative to the predicted target, in metres, as in the public modules. A prior
information matrix is passed as its three distinct entries ``(a00, a01, a11)``.

Critical points on C_r. ``df/dβ`` has the sign of a polynomial ``p(t)`` of degree ≤ 10 in
``t = tan(β/2)`` (built exactly as before, :func:`_critical_poly`), and only its real roots on the
arc, ``|t| ≤ t_hi ≤ 1``, matter. They are found by real-root isolation through derivatives
(:func:`_real_roots`): between consecutive real roots of ``p'`` the polynomial ``p`` is monotone,
so each such interval holds at most one root of ``p``, found where ``p`` changes sign by a
bracketed Newton iteration; the roots of ``p'`` come the same way from those of ``p''``, down to
a linear polynomial. In exact arithmetic this finds every real root of ``p`` in the interval
(no root is lost to a pair of complex eigenvalues), and a minimum of ``f`` inside an arc is a
sign change of ``p`` from − to +. The roots of ``p'`` are kept as candidates too, so that a pair
of roots closer together than rounding can tell apart still leaves a point of the same value.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# The shapes of the feasible set, numbered as FeasibleCase.
CASE_I, CASE_II, CASE_III, CASE_IV = 1, 2, 3, 4

# Relative tolerance under which two objective values count as a tie (App. J degenerate cases).
TIE_REL = 1e-9
# Slack, in t = tan(β/2) and in cos ω, for deciding that a critical point lies on an arc.
ARC_TOL = 1e-9

# One sensor's prepared geometry, a row of floats (see _prepare).
G_CASE, G_N, G_COS, G_SIN, G_TLO, G_THI, G_COSW, G_STEP, G_KEEP, G_NFIX, G_FIX = range(11)
GEO_SIZE = G_FIX + 10  # up to five fixed candidates (A, D, B or E, G, F, A, B), x then y

_DEG = 10
# Fixed points, roots of p and of p' on the arc, four keep-out directions: at most 5 + 10 + 9 + 4.
_MAX_CANDIDATES = 28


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
# num is real, so only these two real parts of the map are needed: Re(num·den·M) =
# num·(Re den·Re M − Im den·Im M).
_CRIT_RE = np.ascontiguousarray(_CRIT_TO_T.real)
_CRIT_IM = np.ascontiguousarray(_CRIT_TO_T.imag)


@njit(cache=True)
def classify(n: float, r: float, rho: float) -> int:
    """Which of the four cases (Z §IV A–D) the feasible set is in (as geometry.classify)."""
    if rho > n + r:
        return CASE_IV
    if rho <= n - r:
        return CASE_I
    if rho * rho > n * n - r * r:
        return CASE_II
    return CASE_III


@njit(cache=True)
def _clip1(x: float) -> float:
    return max(-1.0, min(1.0, x))


@njit(cache=True)
def prepare(c0: float, c1: float, r: float, rho: float, geo: np.ndarray) -> None:
    """Closed-form geometry of Θ for one sensor, written into ``geo`` (GEO_SIZE,).

    The fixed candidates are the ends and middles of Θ's arcs; on C_r, β is the angle seen from
    C measured from the direction towards O, and the arcs of Θ on C_r are t_lo ≤ |t| ≤ t_hi.
    """
    n = math.hypot(c0, c1)
    case = classify(n, r, rho)
    if n > 0.0:
        cs, sn = c0 / n, c1 / n
    else:
        cs, sn = 1.0, 0.0
    t_lo = 0.0
    t_hi = 0.0
    cos_omega = 1.0
    k = 0
    if case == CASE_I:
        beta = math.acos(min(1.0, r / n)) if n > 0.0 else 0.0
        t_hi = math.tan(beta / 2.0)
        for angle in (-beta, 0.0, beta):  # A, D, B
            cb, sb = math.cos(angle), math.sin(angle)
            geo[G_FIX + k] = c0 + r * (-cb * cs + sb * sn)
            geo[G_FIX + 5 + k] = c1 + r * (-cb * sn - sb * cs)
            k += 1
    elif case == CASE_II or case == CASE_III:
        cos_omega = _clip1((rho * rho + n * n - r * r) / (2.0 * rho * n))
        so = math.sqrt(max(0.0, 1.0 - cos_omega * cos_omega))
        for sgn in (-1.0, 0.0, 1.0):  # E, G, F
            if sgn != 0.0:
                cw, sw = cos_omega, sgn * so
            else:
                cw, sw = 1.0, 0.0
            geo[G_FIX + k] = rho * (cw * cs - sw * sn)
            geo[G_FIX + 5 + k] = rho * (cw * sn + sw * cs)
            k += 1
        if case == CASE_III:
            beta = math.acos(min(1.0, r / n))
            beta_e = math.acos(_clip1((n * n + r * r - rho * rho) / (2.0 * n * r)))
            if beta > beta_e:
                t_lo, t_hi = math.tan(beta_e / 2.0), math.tan(beta / 2.0)
                for angle in (-beta, beta):  # A, B (E, F are already in)
                    cb, sb = math.cos(angle), math.sin(angle)
                    geo[G_FIX + k] = c0 + r * (-cb * cs + sb * sn)
                    geo[G_FIX + 5 + k] = c1 + r * (-cb * sn - sb * cs)
                    k += 1
    geo[G_CASE] = case
    geo[G_N] = n
    geo[G_COS] = cs
    geo[G_SIN] = sn
    geo[G_TLO] = t_lo
    geo[G_THI] = t_hi
    geo[G_COSW] = cos_omega
    geo[G_STEP] = 1.0 if (t_hi > 0.0 and r > 0.0) else 0.0
    geo[G_KEEP] = 1.0 if (case == CASE_II or case == CASE_III) else 0.0
    geo[G_NFIX] = k


@njit(cache=True)
def _critical_poly(n, cs, sn, r, a00, a01, a11, a, b, poly):
    """Ascending t-coefficients of (1 + t²)⁵ times the numerator of df/dβ on C_r, into ``poly``.

    Works in a frame turned so that ``c = (‖c‖, 0)``; there ``w`` and ``q`` on C_r are
    trigonometric polynomials of degree 1 and 2 in the angle α' = π + β, and their Laurent
    coefficients in ``z = e^{iα'}`` give those of ``num`` and ``den`` (degrees 2 and 3); one fixed
    matrix maps the products ``num_j den_k`` to the polynomial in t.
    """
    T = a00 + a11
    D = a00 * a11 - a01 * a01
    b00 = cs * cs * a00 + 2.0 * cs * sn * a01 + sn * sn * a11
    b01 = cs * sn * (a11 - a00) + (cs * cs - sn * sn) * a01
    q1 = r * n * complex(b00, -b01)
    q2 = 0.25 * r * r * complex(2.0 * b00 - T, -2.0 * b01)
    q = (q2.conjugate(), q1.conjugate(), complex(n * n * b00 + 0.5 * r * r * T, 0.0), q1, q2)
    w1 = r * n
    w0 = n * n + r * r
    ww0 = w1 * w1
    ww1 = 2.0 * w0 * w1
    ww2 = w0 * w0 + 2.0 * w1 * w1
    ta, dat, ab = T + a, D + a * T, a * b
    num = (ta * ww0, ta * ww1 + b * w1, ta * ww2 + b * w0, ta * ww1 + b * w1, ta * ww0)
    # w·q, exponents −3..3 (w = w1 z⁻¹ + w0 + w1 z).
    wq = np.zeros(7, dtype=np.complex128)
    for j in range(5):
        wq[j] += w1 * q[j]
        wq[j + 1] += w0 * q[j]
        wq[j + 2] += w1 * q[j]
    den = (
        -a * wq[0],
        dat * ww0 + b * q[0] - a * wq[1],
        dat * ww1 + b * q[1] + ab * w1 - a * wq[2],
        dat * ww2 + b * q[2] + ab * w0 - a * wq[3],
        dat * ww1 + b * q[3] + ab * w1 - a * wq[4],
        dat * ww0 + b * q[4] - a * wq[5],
        -a * wq[6],
    )
    for k in range(_DEG + 1):
        poly[k] = 0.0
    for j in range(5):
        for l in range(7):
            row = 7 * j + l
            dr, di = den[l].real, den[l].imag
            nj = num[j]
            for k in range(_DEG + 1):
                poly[k] += nj * (dr * _CRIT_RE[row, k] - di * _CRIT_IM[row, k])


@njit(cache=True)
def _horner(coef, deg, t):
    v = coef[deg]
    for i in range(deg - 1, -1, -1):
        v = v * t + coef[i]
    return v


@njit(cache=True)
def _horner_bound(coef, deg, t):
    """``p(t)`` and ``Σ|p_i||t|^i``, the scale of the rounding error in evaluating it."""
    v = coef[deg]
    va = abs(coef[deg])
    at = abs(t)
    for i in range(deg - 1, -1, -1):
        v = v * t + coef[i]
        va = va * at + abs(coef[i])
    return v, va


@njit(cache=True)
def _root_in(p, dp, deg, u, v, fu):
    """The root of ``p`` (monotone on [u, v], ``p(u)·p(v) < 0``), Newton kept inside the bracket."""
    x = 0.5 * (u + v)
    dx_old = v - u
    dx = dx_old
    f, fa = _horner_bound(p, deg, x)
    df = _horner(dp, deg - 1, x)
    for _ in range(100):
        # Once |p(x)| is at the level of its own rounding error no step can tell better points.
        if abs(f) <= 4.4e-16 * fa:
            return x
        if (f > 0.0) == (fu > 0.0):
            u = x
        else:
            v = x
        # A Newton step only while it stays in the bracket and at least halves the step before
        # it; otherwise bisect (rtsafe): the bracket keeps the iteration from leaving the root.
        newton = df != 0.0 and abs(2.0 * f) <= abs(dx_old * df)
        if newton:
            x_new = x - f / df
            newton = u < x_new < v
        dx_old = dx
        if newton:
            dx = x_new - x
        else:
            x_new = 0.5 * (u + v)
            dx = x_new - x
        if x_new == x or abs(dx) <= 2.2e-16 * (1.0 + abs(x)):
            return x_new
        x = x_new
        f, fa = _horner_bound(p, deg, x)
        df = _horner(dp, deg - 1, x)
    return x


@njit(cache=True)
def _real_roots(poly, deg, lo, hi, roots, extra):
    """Real roots of ``poly`` (ascending, degree ``deg`` ≥ 1) in [lo, hi], ascending.

    Writes them into ``roots`` and the roots of its derivative in [lo, hi] into ``extra``;
    returns the two counts.
    """
    der = np.zeros((deg + 1, deg + 1))
    for i in range(deg + 1):
        der[0, i] = poly[i]
    for k in range(1, deg + 1):
        for i in range(deg - k + 1):
            der[k, i] = der[k - 1, i + 1] * (i + 1)
    # brk: the roots of the (k+1)-th derivative found so far, ascending; between two of them
    # (or lo, hi) the k-th derivative is monotone.
    brk = np.empty(deg + 2)
    nbrk = 0
    new = np.empty(deg + 2)
    for k in range(deg - 1, -1, -1):
        dk = deg - k
        cnt = 0
        u = lo
        fu = _horner(der[k], dk, u)
        for j in range(nbrk + 1):
            v = brk[j] if j < nbrk else hi
            fv = _horner(der[k], dk, v)
            if fu == 0.0:
                if cnt == 0 or new[cnt - 1] != u:
                    new[cnt] = u
                    cnt += 1
            elif fv != 0.0 and (fu < 0.0) != (fv < 0.0):  # signs, not a product that may underflow
                new[cnt] = _root_in(der[k], der[k + 1], dk, u, v, fu)
                cnt += 1
            u, fu = v, fv
        if fu == 0.0 and (cnt == 0 or new[cnt - 1] != u):
            new[cnt] = u
            cnt += 1
        if k == 0:
            for j in range(cnt):
                roots[j] = new[j]
            for j in range(nbrk):
                extra[j] = brk[j]
            return cnt, nbrk
        for j in range(cnt):
            brk[j] = new[j]
        nbrk = cnt
    return 0, 0


@njit(cache=True)
def trace_at(a00, a01, a11, a, b, x, y):
    """``tr((A + sensor information at s = (x, y))⁻¹)``, the rational form of single_sensor_trace."""
    T = a00 + a11
    D = a00 * a11 - a01 * a01
    w = x * x + y * y
    q = a00 * x * x + 2.0 * a01 * x * y + a11 * y * y
    return w * ((T + a) * w + b) / (((D + a * T) * w + a * b - a * q) * w + b * q)


@njit(cache=True)
def _objective_at(a00, a01, a11, a, b, x, y):
    if x * x + y * y == 0.0:
        return (a00 + a11) / (a00 * a11 - a01 * a01)  # on the target: treated as no measurement
    return trace_at(a00, a01, a11, a, b, x, y)


@njit(cache=True)
def solve(geo, c0, c1, r, rho, a00, a01, a11, a, b, out):
    """Optimum of one prepared sensor for the prior ``(a00, a01, a11)`` and weights ``(a, b)``.

    Writes ``(s_x, s_y, f(s), candidates)`` into ``out`` (4,).
    """
    case = int(geo[G_CASE])
    n = geo[G_N]
    if case == CASE_IV:
        # Straight away from the target by r (Z 61); on the prediction itself, stay.
        sx, sy = (c0 * ((n + r) / n), c1 * ((n + r) / n)) if n != 0.0 else (c0, c1)
        out[0], out[1], out[2], out[3] = sx, sy, _objective_at(a00, a01, a11, a, b, sx, sy), 1.0
        return
    if a == 0.0 and b == 0.0:
        scale = max(n - r, rho) / n
        sx, sy = c0 * scale, c1 * scale
        out[0], out[1], out[2], out[3] = sx, sy, _objective_at(a00, a01, a11, a, b, sx, sy), 1.0
        return
    xs = np.empty(_MAX_CANDIDATES)
    ys = np.empty(_MAX_CANDIDATES)
    k = int(geo[G_NFIX])
    for j in range(k):
        xs[j] = geo[G_FIX + j]
        ys[j] = geo[G_FIX + 5 + j]
    if geo[G_STEP] != 0.0:
        poly = np.empty(_DEG + 1)
        _critical_poly(n, geo[G_COS], geo[G_SIN], r, a00, a01, a11, a, b, poly)
        scale = 0.0
        for i in range(_DEG + 1):
            scale = max(scale, abs(poly[i]))
        deg = _DEG
        if scale > 0.0:
            while deg > 0 and abs(poly[deg]) <= 1e-13 * scale:
                deg -= 1  # a vanishing top degree only moves roots to t = ∞ (β = π, off the arcs)
        if scale > 0.0 and deg > 0:
            t_lo, t_hi = geo[G_TLO], geo[G_THI]
            roots = np.empty(_DEG + 1)
            extra = np.empty(_DEG + 1)
            nr, ne = _real_roots(poly, deg, -(t_hi + ARC_TOL), t_hi + ARC_TOL, roots, extra)
            m0, m1 = -c0 / n, -c1 / n
            for j in range(nr + ne):
                t = roots[j] if j < nr else extra[j - nr]
                if abs(t) < t_lo - ARC_TOL:
                    continue  # between the two C_r arcs of case III: behind C_ρ
                # s = c + r(cos β·m + sin β·Jm), m = −c/‖c‖, in rational form of t.
                dd = 1.0 + t * t
                cb, sb = (1.0 - t * t) / dd, 2.0 * t / dd
                xs[k] = c0 + r * (cb * m0 - sb * m1)
                ys[k] = c1 + r * (cb * m1 + sb * m0)
                k += 1
    if geo[G_KEEP] != 0.0:
        # Where eᵀAe is extremal on C_ρ: the eigen-directions of A and their opposites.
        base = 0.5 * math.atan2(2.0 * a01, a00 - a11)
        for j in range(4):
            ang = base + (0.5 * math.pi) * j
            ex, ey = math.cos(ang), math.sin(ang)
            if ex * c0 + ey * c1 >= n * (geo[G_COSW] - ARC_TOL):
                xs[k] = rho * ex
                ys[k] = rho * ey
                k += 1
    # The best candidate; among those within TIE_REL of it, the one nearest the straight path to
    # the target (‖s‖ + ‖s − c‖ is ‖c‖ exactly on it): D along C_r, G along C_ρ, as the paper.
    f = np.empty(k)
    best = 0
    for j in range(k):
        f[j] = trace_at(a00, a01, a11, a, b, xs[j], ys[j])
        if f[j] < f[best]:
            best = j
    fmin = f[best]
    limit = fmin + TIE_REL * abs(fmin)
    pick = best
    score_best = math.inf
    ties = 0
    for j in range(k):
        if f[j] <= limit:
            ties += 1
            score = math.hypot(xs[j], ys[j]) + math.hypot(xs[j] - c0, ys[j] - c1)
            if score < score_best:
                score_best = score
                pick = j
    if ties == 1:
        pick = best
    out[0], out[1], out[2], out[3] = xs[pick], ys[pick], f[pick], k


@njit(cache=True)
def solve_many(A, c, r, rho, w, s_out, f_out, case_out, k_out):
    """Independent single-sensor optima: sensor i with prior ``A[i]`` (3,) = (a00, a01, a11)."""
    geo = np.empty(GEO_SIZE)
    out = np.empty(4)
    for i in range(c.shape[0]):
        prepare(c[i, 0], c[i, 1], r[i], rho[i], geo)
        solve(geo, c[i, 0], c[i, 1], r[i], rho[i], A[i, 0], A[i, 1], A[i, 2], w[i, 0], w[i, 1], out)
        s_out[i, 0], s_out[i, 1], f_out[i], k_out[i] = out[0], out[1], out[2], int(out[3])
        case_out[i] = int(geo[G_CASE])


@njit(cache=True)
def _info(x, y, a, b, row):
    """One sensor's information ``a ssᵀ/w + b JssᵀJᵀ/w²`` as (xx, xy, yy); none on the target."""
    w = x * x + y * y
    if w == 0.0:
        row[0] = row[1] = row[2] = 0.0
        return
    ka = a / w
    kb = b / (w * w)
    row[0] = ka * x * x + kb * y * y
    row[1] = (ka - kb) * x * y
    row[2] = ka * y * y + kb * x * x


@njit(cache=True)
def _total(A, infos):
    """``A + Σ infos`` as (xx, xy, yy), summed in sensor order."""
    s0, s1, s2 = infos[0, 0], infos[0, 1], infos[0, 2]
    for i in range(1, infos.shape[0]):
        s0 += infos[i, 0]
        s1 += infos[i, 1]
        s2 += infos[i, 2]
    return A[0] + s0, A[1] + s1, A[2] + s2


@njit(cache=True)
def _trace_inv(t0, t1, t2):
    return (t0 + t2) / (t0 * t2 - t1 * t1)


@njit(cache=True)
def gauss_seidel(A, c, r, rho, w, max_sweeps, rel_tol, s, history):
    """Algorithm 1 on prepared arrays: writes the positions into ``s`` (M, 2) and the objective
    before and after each sweep into ``history`` (max_sweeps + 1,); returns the sweeps run."""
    m = c.shape[0]
    geo = np.empty((m, GEO_SIZE))
    infos = np.empty((m, 3))
    for i in range(m):
        prepare(c[i, 0], c[i, 1], r[i], rho[i], geo[i])
        s[i, 0], s[i, 1] = c[i, 0], c[i, 1]
        _info(s[i, 0], s[i, 1], w[i, 0], w[i, 1], infos[i])
    f_prev = _trace_inv(*_total(A, infos))
    history[0] = f_prev
    out = np.empty(4)
    sweeps = 0
    for sweep in range(1, max_sweeps + 1):
        sweeps = sweep
        # Re-summed each sweep so that the running total cannot drift.
        t0, t1, t2 = _total(A, infos)
        for i in range(m):
            f0, f1, f2 = t0 - infos[i, 0], t1 - infos[i, 1], t2 - infos[i, 2]
            solve(geo[i], c[i, 0], c[i, 1], r[i], rho[i], f0, f1, f2, w[i, 0], w[i, 1], out)
            s[i, 0], s[i, 1] = out[0], out[1]
            _info(out[0], out[1], w[i, 0], w[i, 1], infos[i])
            t0, t1, t2 = f0 + infos[i, 0], f1 + infos[i, 1], f2 + infos[i, 2]
        f_new = _trace_inv(*_total(A, infos))
        history[sweep] = f_new
        converged = abs(f_prev - f_new) < rel_tol * abs(f_prev)
        f_prev = f_new
        if converged:
            break
    return sweeps


# --- The baselines' inner loops (GBES, GDC): same arithmetic as the numpy they replace. ---


@njit(cache=True)
def exhaustive_search(A, grids, sizes, w, best_idx):
    """GBES: the combination of grid points (one per sensor) with the least ``tr(I⁻¹)``.

    ``grids`` (M, K, 2) holds sensor i's ``sizes[i]`` points first. Combinations are visited in
    C order (the last sensor fastest) and the total summed in sensor order, so the first minimum
    is the one an argmin over the whole (∏ sizes) stack would return. Writes ``best_idx`` (M,).
    """
    m = grids.shape[0]
    info = np.empty((m, grids.shape[1], 3))
    for i in range(m):
        for j in range(sizes[i]):
            _info(grids[i, j, 0], grids[i, j, 1], w[i, 0], w[i, 1], info[i, j])
    part = np.empty((m + 1, 3))  # part[l]: A plus the first l sensors' chosen information
    part[0, 0], part[0, 1], part[0, 2] = A[0], A[1], A[2]
    idx = np.zeros(m, dtype=np.int64)
    for l in range(m):
        for e in range(3):
            part[l + 1, e] = part[l, e] + info[l, 0, e]
    best = math.inf
    while True:
        f = _trace_inv(part[m, 0], part[m, 1], part[m, 2])
        if f < best:
            best = f
            best_idx[:] = idx
        # Odometer step: advance the last sensor, carrying into the ones before it.
        l = m - 1
        while l >= 0 and idx[l] == sizes[l] - 1:
            idx[l] = 0
            l -= 1
        if l < 0:
            return
        idx[l] += 1
        for k in range(l, m):
            for e in range(3):
                part[k + 1, e] = part[k, e] + info[k, idx[k], e]


@njit(cache=True)
def project(px, py, c0, c1, r, rho):
    """The feasible point nearest to ``p``: among ``p``, its radial projections onto C_r and
    C_ρ, the corners E, F and the point closest to the target (the set is not convex); in case
    IV the case-IV point. Returns ``(x, y)``."""
    n = math.hypot(c0, c1)
    if classify(n, r, rho) == CASE_IV:
        if n == 0.0:
            return c0, c1
        return c0 * ((n + r) / n), c1 * ((n + r) / n)
    dx, dy = px - c0, py - c1
    dn = math.sqrt(dx * dx + dy * dy)
    pn = math.sqrt(px * px + py * py)
    if dn <= r and pn >= rho:
        return px, py
    ux, uy = c0 / n, c1 / n
    cx = np.empty(5)
    cy = np.empty(5)
    k = 0
    if r != 0.0 and abs(n - r) <= rho <= n + r:  # the corners E, F
        phi_c = math.atan2(c1, c0)
        omega = math.acos(_clip1((rho * rho + n * n - r * r) / (2.0 * rho * n)))
        cx[0], cy[0] = rho * math.cos(phi_c - omega), rho * math.sin(phi_c - omega)
        cx[1], cy[1] = rho * math.cos(phi_c + omega), rho * math.sin(phi_c + omega)
        k = 2
    if dn > 0.0:
        cx[k], cy[k] = c0 + r * (dx / dn), c1 + r * (dy / dn)
    else:
        cx[k], cy[k] = c0 + r * ux, c1 + r * uy
    if pn > 0.0:
        cx[k + 1], cy[k + 1] = rho * (px / pn), rho * (py / pn)
    else:
        cx[k + 1], cy[k + 1] = rho * ux, rho * uy
    scale = max(n - r, rho) / n
    cx[k + 2], cy[k + 2] = c0 * scale, c1 * scale  # always feasible: the choice is never empty
    k += 3
    best, best_d = k - 1, math.inf
    for j in range(k):
        ex, ey = cx[j] - c0, cy[j] - c1
        if math.sqrt(ex * ex + ey * ey) <= r + 1e-9 and math.sqrt(cx[j] * cx[j] + cy[j] * cy[j]) >= rho - 1e-9:
            qx, qy = cx[j] - px, cy[j] - py
            d = math.sqrt(qx * qx + qy * qy)
            if d < best_d:
                best, best_d = j, d
    return cx[best], cy[best]


@njit(cache=True)
def objective_gradient(A, s, w, grad):
    """∂ tr(I⁻¹)/∂s_i for every sensor into ``grad`` (M, 2): with the others folded into
    ``A_i``, ``∂f/∂s = 2 f_w s + 2 f_q A_i s`` of the rational form in ``w = sᵀs``, ``q = sᵀA_i s``."""
    m = s.shape[0]
    infos = np.empty((m, 3))
    for i in range(m):
        _info(s[i, 0], s[i, 1], w[i, 0], w[i, 1], infos[i])
    t0, t1, t2 = _total(A, infos)
    for i in range(m):
        a, b = w[i, 0], w[i, 1]
        x, y = s[i, 0], s[i, 1]
        ww = x * x + y * y
        if (a == 0.0 and b == 0.0) or ww == 0.0:
            grad[i, 0] = grad[i, 1] = 0.0  # no say in the objective / on the prediction
            continue
        a00, a01, a11 = t0 - infos[i, 0], t1 - infos[i, 1], t2 - infos[i, 2]
        T = a00 + a11
        D = a00 * a11 - a01 * a01
        as0 = a00 * x + a01 * y
        as1 = a01 * x + a11 * y
        q = x * as0 + y * as1
        num = ww * ((T + a) * ww + b)
        den = ((D + a * T) * ww + a * b - a * q) * ww + b * q
        num_w = 2.0 * (T + a) * ww + b
        den_w = 2.0 * (D + a * T) * ww + a * b - a * q
        den_q = b - a * ww
        f_w = (num_w * den - num * den_w) / (den * den)
        f_q = -num * den_q / (den * den)
        grad[i, 0] = 2.0 * f_w * x + 2.0 * f_q * as0
        grad[i, 1] = 2.0 * f_w * y + 2.0 * f_q * as1


@njit(cache=True)
def projected_descent(A, c, r, rho, w, free, step, iterations, s):
    """GDC: ``s ← Π(s − step·∇f)`` for the ``free`` sensors, from ``s`` (their projections of
    staying), until ``iterations`` steps or no sensor moved more than 1 µm. ``s`` is updated."""
    m = c.shape[0]
    grad = np.empty((m, 2))
    new = np.empty((m, 2))
    for _ in range(iterations):
        objective_gradient(A, s, w, grad)
        moved = 0.0
        for i in range(m):
            if free[i]:
                new[i, 0], new[i, 1] = project(
                    s[i, 0] - step * grad[i, 0], s[i, 1] - step * grad[i, 1], c[i, 0], c[i, 1], r[i], rho[i]
                )
            else:
                new[i, 0], new[i, 1] = s[i, 0], s[i, 1]
            moved = max(moved, math.hypot(new[i, 0] - s[i, 0], new[i, 1] - s[i, 1]))
        s[:, :] = new
        if moved < 1e-6:
            return


@njit(cache=True)
def boundary_points(c, r, rho, u, out):
    """RM: the point of each sensor's Θ at the fraction ``u[i]`` of its length, into ``out``.

    Θ's arcs as geometry.facing_boundary builds them (cases I–III; no sensor in case IV here),
    walked as geometry._chain_point walks them: the same operations, so the same points.
    """
    for i in range(c.shape[0]):
        c0, c1, ri, rhoi = c[i, 0], c[i, 1], r[i], rho[i]
        n = math.hypot(c0, c1)
        case = classify(n, ri, rhoi)
        phi_c = math.atan2(c1, c0)
        beta = math.acos(_clip1(ri / n)) if n > 0.0 else 0.0
        # Up to three arcs: centre, radius, start angle, signed sweep.
        cx = np.zeros(3)
        cy = np.zeros(3)
        rad = np.zeros(3)
        start = np.zeros(3)
        sweep = np.zeros(3)
        if case == CASE_I:
            k = 1
            cx[0], cy[0], rad[0], start[0], sweep[0] = c0, c1, ri, phi_c + math.pi + beta, -2.0 * beta
        else:
            omega = math.acos(_clip1((rhoi * rhoi + n * n - ri * ri) / (2.0 * rhoi * n)))
            if case == CASE_II:
                k = 1
                rad[0], start[0], sweep[0] = rhoi, phi_c - omega, 2.0 * omega
            else:
                k = 3
                beta_e = math.acos(_clip1((n * n + ri * ri - rhoi * rhoi) / (2.0 * n * ri)))
                side = beta - beta_e
                cx[0], cy[0], rad[0], start[0], sweep[0] = c0, c1, ri, phi_c + math.pi + beta, -side
                rad[1], start[1], sweep[1] = rhoi, phi_c - omega, 2.0 * omega
                cx[2], cy[2], rad[2], start[2], sweep[2] = c0, c1, ri, phi_c + math.pi - beta_e, -side
        bounds = np.zeros(4)
        total = 0.0
        for j in range(k):
            bounds[j + 1] = bounds[j] + rad[j] * abs(sweep[j])
            total = total + rad[j] * abs(sweep[j])
        dist = total * u[i]  # = rng.uniform(0, total) for the same draw
        j = 0
        while j + 1 < k and bounds[j + 1] <= dist:
            j += 1
        length = rad[j] * abs(sweep[j])
        frac = 0.0 if length == 0.0 else min(1.0, (dist - bounds[j]) / length)
        alpha = start[j] + frac * sweep[j]
        out[i, 0] = math.cos(alpha) * rad[j] + cx[j]
        out[i, 1] = math.sin(alpha) * rad[j] + cy[j]
