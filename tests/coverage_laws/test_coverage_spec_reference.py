"""The coverage maths held to an independent reference written from SPEC.md §6.

Every ``ref_*`` function below is written straight from the equations of the specification
(`shared/spec/SPEC.md`, section 6, "Coverage with avoidance and proximity"), in plain loops or
plain numpy, without looking at how :mod:`testbed.coverage` computes them. The library is driven
only through its public API. Both sides evaluate the same formula, so the tolerances are tight
(relative 1e-9 or better); where a sum can cancel to zero, the absolute tolerance is scaled by the
sum of the absolute values of its terms.

The 2-D trapezoid rule is written here as the sum over grid cells of ``s² ×`` the mean of the
cell's four corner values, a different route to the same quadrature as the library's node weights.

The library's default follows the letter of the spec everywhere; its one documented option, the
avoidance value inside the safety radius with ``inner_value="modified"``, is checked against its
own reference too.
"""

import math

import numpy as np
import pytest

from testbed.coverage import (
    THESIS_GRID,
    AvoidanceParams,
    ControllerParams,
    CoverageController,
    CoverageMap,
    GlobalCoverage,
    Grid,
    PairParams,
    ProximityParams,
    SensingParams,
    SensingTrace,
    UnicycleGains,
    avoidance_gradient,
    avoidance_objective,
    avoidance_proximity,
    coverage_error,
    coverage_gradient,
    coverage_gradient_full,
    update_full,
    delta_norm,
    footprint,
    proximity_gradient,
    proximity_objective,
    sensing,
    sensing_derivative,
    sensing_full,
    unicycle_command,
)

RTOL = 1e-9


# ---------------------------------------------------------------------------------------------
# Reference implementation, straight from SPEC.md §6 (P_ij = I throughout).
# ---------------------------------------------------------------------------------------------


def ref_avoidance_value(d, R, r):
    """``v^a = (min(0, (D² − R²)/(D² − r²)))²`` with ``D² = dᵀd`` (T 2).

    The spec modifies only the *gradient* inside ``r`` (T 18); the value keeps ``r``.
    """
    D2 = d[0] * d[0] + d[1] * d[1]
    if D2 == r * r:
        return math.inf  # (D² − R²) / 0⁻ ... the objective's pole at D = r; not sampled
    ratio = (D2 - R * R) / (D2 - r * r)
    return min(0.0, ratio) ** 2


def ref_avoidance_gradient(d, R, r, k):
    """∇_{x_i} v^a: 0 for D ≥ R; 4(R² − r²)(D² − R²)/(D² − r²)³ · d for r < D < R; the same with
    r → k·r for D ≤ r (T 18)."""
    D2 = d[0] * d[0] + d[1] * d[1]
    if D2 >= R * R:
        return np.zeros(2)
    rho = r if D2 > r * r else k * r
    c = 4.0 * (R * R - rho * rho) * (D2 - R * R) / (D2 - rho * rho) ** 3
    return np.array([c * d[0], c * d[1]])


def ref_avoidance_value_modified(d, R, r, k):
    """The objective whose gradient (T 18) is, ((D² − R²)/(D² − ρ²))² with ρ = k·r inside r.

    Not in the spec (which keeps r in the value); used only to state what the library computes.
    """
    D2 = d[0] * d[0] + d[1] * d[1]
    if D2 >= R * R:
        return 0.0
    rho = r if D2 > r * r else k * r
    return ((D2 - R * R) / (D2 - rho * rho)) ** 2


def ref_proximity_value(d, R_hat):
    """``v^p = max(0, ‖d‖² − R̂²)²`` (T 5)."""
    return max(0.0, d[0] * d[0] + d[1] * d[1] - R_hat * R_hat) ** 2


def ref_proximity_gradient(d, R_hat):
    """``∇v^p = 4 max(0, ‖d‖² − R̂²) d`` (T 6)."""
    e = max(0.0, d[0] * d[0] + d[1] * d[1] - R_hat * R_hat)
    return np.array([4.0 * e * d[0], 4.0 * e * d[1]])


def ref_delta_norm(values, grads, gammas):
    """δ = 2: ``v_i = sqrt(Σ_j (γ_ij v_ij)²)``, ``∇v_i = (1/v_i) Σ_j γ_ij² v_ij ∇v_ij`` (0 if v_i = 0)."""
    total = 0.0
    for v, g in zip(values, gammas):
        total += (g * v) ** 2
    vi = math.sqrt(total)
    grad = np.zeros(2)
    if vi == 0.0:
        return 0.0, grad
    for v, dv, g in zip(values, grads, gammas):
        grad += g * g * v * np.asarray(dv, dtype=float)
    return vi, grad / vi


def ref_delta_norm_scale(values, grads, gammas):
    """Σ_j |γ_ij² v_ij ∇v_ij| / v_i: the size of the terms of ∇v_i, for absolute tolerances."""
    vi = math.sqrt(sum((g * v) ** 2 for v, g in zip(values, gammas)))
    if vi == 0.0:
        return 0.0
    return sum(g * g * v * float(np.abs(dv).sum()) for v, dv, g in zip(values, grads, gammas)) / vi


def ref_sensing(p, M, Rs):
    """``S(p) = M/R⁴ · max(0, R² − p)²`` (T 10), elementwise."""
    return M / Rs ** 4 * np.maximum(0.0, Rs * Rs - p) ** 2


def ref_sensing_derivative(p, M, Rs):
    """``S'(p) = −2 M/R⁴ · max(0, R² − p)``, elementwise."""
    return -2.0 * M / Rs ** 4 * np.maximum(0.0, Rs * Rs - p)


def ref_nodes(n_rows, n_cols, s, x0, y0):
    """Node (i, j) (row i, column j) at ``(x0 + s·j, y0 + s·i)``: arrays X, Y of shape (n_rows, n_cols)."""
    X = np.empty((n_rows, n_cols))
    Y = np.empty((n_rows, n_cols))
    for i in range(n_rows):
        X[i, :] = x0 + s * np.arange(n_cols)
        Y[i, :] = y0 + s * i
    return X, Y


def ref_trapezoid_2d(f, s):
    """2-D trapezoid rule over a grid of spacing s: Σ over cells of s² × mean of the 4 corners."""
    f = np.asarray(f, dtype=float)
    corners = f[:-1, :-1] + f[1:, :-1] + f[:-1, 1:] + f[1:, 1:]
    return s * s * 0.25 * float(corners.sum())


def ref_area(n_rows, n_cols, s):
    """The area the nodes span."""
    return (s * (n_cols - 1)) * (s * (n_rows - 1))


def ref_sensing_on_grid(n_rows, n_cols, s, x0, y0, pos, M, Rs):
    X, Y = ref_nodes(n_rows, n_cols, s, x0, y0)
    p = (pos[0] - X) ** 2 + (pos[1] - Y) ** 2
    return ref_sensing(p, M, Rs)


def ref_update(Q, S_prev, S_now, dt, c_star):
    """``Q ← min(Q + ½(S_prev + S)Δt, C*)`` (T 11)."""
    return np.minimum(Q + 0.5 * (S_prev + S_now) * dt, c_star)


def ref_coverage_error(Q, s, c_star):
    """``e = ∬ max(0, C* − Q)³ dx̃ / (C*³ · area)``."""
    n_rows, n_cols = Q.shape
    return ref_trapezoid_2d(np.maximum(0.0, c_star - Q) ** 3, s) / (c_star ** 3 * ref_area(n_rows, n_cols, s))


def ref_coverage_gradient(Q, n_rows, n_cols, s, x0, y0, pos, M, Rs, c_star, phi=None):
    """``a_i = 2 ∬ h'(C* − Q) S'(p) (x_i − x̃) φ dx̃``, ``h'(w) = 3 max(0, w)²``.

    Returns (a_i, scale) with scale = ∬ |integrand| summed over both components.
    """
    X, Y = ref_nodes(n_rows, n_cols, s, x0, y0)
    p = (pos[0] - X) ** 2 + (pos[1] - Y) ** 2
    h1 = 3.0 * np.maximum(0.0, c_star - Q) ** 2
    f = 2.0 * h1 * ref_sensing_derivative(p, M, Rs) * (1.0 if phi is None else phi)
    fx = f * (pos[0] - X)
    fy = f * (pos[1] - Y)
    a = np.array([ref_trapezoid_2d(fx, s), ref_trapezoid_2d(fy, s)])
    scale = ref_trapezoid_2d(np.abs(fx), s) + ref_trapezoid_2d(np.abs(fy), s)
    return a, scale


def ref_wrap(a):
    """Wrap to (−π, π] (SPEC §2: angles that are compared are wrapped to (−π, π])."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


def ref_unicycle(theta, b_ap, b_c, k_hat, k_c, k_omega):
    """(T 17), (T 20) with the default heading: φ = heading of −k̂ b^ap + k^c b^c."""
    h = (math.cos(theta), math.sin(theta))
    u1 = -k_hat * (b_ap[0] * h[0] + b_ap[1] * h[1]) + k_c * (b_c[0] * h[0] + b_c[1] * h[1])
    w = (-k_hat * b_ap[0] + k_c * b_c[0], -k_hat * b_ap[1] + k_c * b_c[1])
    phi = math.atan2(w[1], w[0])
    return u1, k_omega * ref_wrap(phi - theta)


# ---------------------------------------------------------------------------------------------
# Random inputs
# ---------------------------------------------------------------------------------------------


def random_direction(rng):
    a = rng.uniform(-math.pi, math.pi)
    return np.array([math.cos(a), math.sin(a)])


def random_avoidance_radii(rng):
    R = rng.uniform(0.3, 3.0)
    r = rng.uniform(0.1, 0.9) * R
    k = rng.uniform(0.05, 0.9)
    return R, r, k


def avoidance_distance(rng, regime, R, r, k):
    """A distance D in the named regime, away from the poles at D = r and D = k·r."""
    if regime == "D>=R":
        return rng.uniform(R, 3.0 * R)
    if regime == "r<D<R":
        return r + (R - r) * rng.uniform(0.01, 1.0)
    if regime == "kr<D<=r":
        return k * r + (r - k * r) * rng.uniform(0.02, 1.0)
    if regime == "D<kr":
        return k * r * rng.uniform(0.0, 0.95)
    raise AssertionError(regime)


REGIMES = ("D>=R", "r<D<R", "kr<D<=r", "D<kr")


def random_avoidance_cases(rng, regimes, n):
    """n cases (d, R, r, k, regime), each in one of ``regimes``; a few exact boundary cases first."""
    cases = []
    R, r, k = 1.0, 0.5, 0.2
    if "D>=R" in regimes:
        cases.append((np.array([R, 0.0]), R, r, k, "D>=R"))          # D = R exactly
    if "kr<D<=r" in regimes:
        cases.append((np.array([0.0, -r]), R, r, k, "kr<D<=r"))       # D = r exactly (modified)
    if "D<kr" in regimes:
        cases.append((np.zeros(2), R, r, k, "D<kr"))                  # D = 0
    while len(cases) < n:
        R, r, k = random_avoidance_radii(rng)
        regime = regimes[rng.integers(len(regimes))]
        D = avoidance_distance(rng, regime, R, r, k)
        cases.append((D * random_direction(rng), R, r, k, regime))
    return cases


def random_map(rng, shape, c_star, allow_over=False):
    """A partially covered map: smooth random field, some empty and some capped nodes."""
    n_rows, n_cols = shape
    yy, xx = np.meshgrid(np.linspace(0, 1, n_rows), np.linspace(0, 1, n_cols), indexing="ij")
    field = np.zeros(shape)
    for _ in range(4):
        fx, fy, ph = rng.uniform(0.5, 6.0), rng.uniform(0.5, 6.0), rng.uniform(0, 2 * math.pi)
        field += rng.uniform(0.2, 1.0) * np.sin(2 * math.pi * (fx * xx + fy * yy) + ph)
    field = (field - field.min()) / max(field.max() - field.min(), 1e-12)
    Q = c_star * np.clip(1.4 * field - 0.2, 0.0, 1.0)                 # exact zeros and exact C*
    Q *= rng.uniform(0.5, 1.0, shape) ** (rng.uniform() < 0.5)        # sometimes speckled
    if allow_over:
        Q[rng.uniform(size=shape) < 0.05] = c_star * rng.uniform(1.0, 1.5)
    return Q


def random_grid(rng):
    if rng.uniform() < 0.1:
        return THESIS_GRID
    return Grid(
        n_rows=int(rng.integers(2, 50)),
        n_cols=int(rng.integers(2, 50)),
        spacing_m=float(rng.uniform(0.01, 0.15)),
        origin_m=(float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2))),
    )


def grid_extent(grid):
    x0, y0 = grid.origin_m
    return x0, y0, x0 + grid.spacing_m * (grid.n_cols - 1), y0 + grid.spacing_m * (grid.n_rows - 1)


def random_sensing(rng, grid):
    return SensingParams(peak=float(rng.uniform(0.5, 20.0)),
                         radius_m=float(grid.spacing_m * rng.uniform(0.8, 12.0)))


def random_position(rng, grid, margin):
    """Inside the grid, near its border, or partly/fully off it."""
    x0, y0, x1, y1 = grid_extent(grid)
    return np.array([rng.uniform(x0 - margin, x1 + margin), rng.uniform(y0 - margin, y1 + margin)])


# ---------------------------------------------------------------------------------------------
# 0. The reference against itself: the spec's gradients are the derivatives of its values.
# ---------------------------------------------------------------------------------------------


def test_reference_gradients_are_derivatives_of_reference_values():
    rng = np.random.default_rng(100)
    h = 1e-7
    for _ in range(50):
        R, r, k = random_avoidance_radii(rng)
        d = avoidance_distance(rng, "r<D<R", R, r, k) * random_direction(rng)
        R_hat = rng.uniform(0.2, 2.0)
        dp = rng.uniform(1.05, 2.0) * R_hat * random_direction(rng)
        for f, g, x in ((lambda x: ref_avoidance_value(x, R, r), ref_avoidance_gradient(d, R, r, k), d),
                        (lambda x: ref_proximity_value(x, R_hat), ref_proximity_gradient(dp, R_hat), dp)):
            fd = np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(2)])
            np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-6 * (1 + abs(f(x))))


# ---------------------------------------------------------------------------------------------
# 1. Avoidance objective and gradient
# ---------------------------------------------------------------------------------------------


def test_avoidance_value_outside_safety_radius_matches_spec():
    rng = np.random.default_rng(1)
    cases = random_avoidance_cases(rng, ("D>=R", "r<D<R"), 200)
    d = np.array([c[0] for c in cases])
    R = np.array([c[1] for c in cases])
    r = np.array([c[2] for c in cases])
    k = np.array([c[3] for c in cases])
    ref = np.array([ref_avoidance_value(*c[:3]) for c in cases])
    np.testing.assert_allclose(avoidance_objective(d, R, r, k), ref, rtol=RTOL, atol=0.0)
    # Scalar radii, one pair at a time.
    for dc, Rc, rc, kc, _ in cases[:50]:
        np.testing.assert_allclose(avoidance_objective(dc, Rc, rc, kc), [ref_avoidance_value(dc, Rc, rc)],
                                   rtol=RTOL, atol=0.0)
    assert np.all(avoidance_objective(d, R, r, k)[ref == 0.0] == 0.0)


@pytest.mark.parametrize("regime", REGIMES)
def test_avoidance_gradient_matches_spec_in_every_regime(regime):
    rng = np.random.default_rng(2 + REGIMES.index(regime))
    cases = random_avoidance_cases(rng, (regime,), 60)
    d = np.array([c[0] for c in cases])
    R = np.array([c[1] for c in cases])
    r = np.array([c[2] for c in cases])
    k = np.array([c[3] for c in cases])
    ref = np.array([ref_avoidance_gradient(*c[:4]) for c in cases])
    got = avoidance_gradient(d, R, r, k)
    assert got.shape == (len(cases), 2)
    np.testing.assert_allclose(got, ref, rtol=RTOL, atol=1e-14 * np.abs(ref).max())
    if regime == "D>=R":
        assert np.all(got == 0.0)
    for dc, Rc, rc, kc, _ in cases[:20]:
        np.testing.assert_allclose(avoidance_gradient(dc, Rc, rc, kc)[0], ref_avoidance_gradient(dc, Rc, rc, kc),
                                   rtol=RTOL, atol=1e-300)


def test_avoidance_modified_gradient_uses_inner_factor_k():
    """(T 18) inside r: the formula with k·r, for several k at the same offset (default k = 0.2)."""
    rng = np.random.default_rng(6)
    for _ in range(50):
        R, r, _ = random_avoidance_radii(rng)
        d = r * rng.uniform(0.6, 1.0) * random_direction(rng)
        for k in (0.2, rng.uniform(0.05, 0.55)):
            np.testing.assert_allclose(avoidance_gradient(d, R, r, k)[0], ref_avoidance_gradient(d, R, r, k),
                                       rtol=RTOL)
        np.testing.assert_allclose(avoidance_gradient(d, R, r)[0], ref_avoidance_gradient(d, R, r, 0.2), rtol=RTOL)


def test_avoidance_value_inside_safety_radius_is_the_modified_objective():
    """The library's option inner_value="modified" (documented in objectives.py): the value of (T 2)
    with r → k·r inside r."""
    rng = np.random.default_rng(7)
    cases = random_avoidance_cases(rng, ("kr<D<=r", "D<kr"), 100)
    for dc, Rc, rc, kc, _ in cases:
        np.testing.assert_allclose(avoidance_objective(dc, Rc, rc, kc, inner_value="modified"),
                                   [ref_avoidance_value_modified(dc, Rc, rc, kc)], rtol=RTOL)


def test_avoidance_value_inside_safety_radius_matches_spec():
    rng = np.random.default_rng(8)
    cases = [c for c in random_avoidance_cases(rng, ("kr<D<=r", "D<kr"), 100)
             if c[0] @ c[0] != c[2] ** 2]   # D = r exactly is the pole of the spec's value
    got = np.array([avoidance_objective(*c[:4])[0] for c in cases])
    ref = np.array([ref_avoidance_value(*c[:3]) for c in cases])
    np.testing.assert_allclose(got, ref, rtol=RTOL, atol=0.0)


# ---------------------------------------------------------------------------------------------
# 2. Proximity objective and gradient
# ---------------------------------------------------------------------------------------------


def test_proximity_objective_and_gradient_match_spec():
    rng = np.random.default_rng(10)
    ds, rhs = [np.array([1.5, 0.0]), np.array([0.0, 0.0])], [1.5, 1.5]   # D = R̂ exactly; D = 0
    for _ in range(200):
        R_hat = rng.uniform(0.1, 4.0)
        D = R_hat * (rng.uniform(0.0, 1.0) if rng.uniform() < 0.4 else rng.uniform(1.0, 3.0))
        ds.append(D * random_direction(rng))
        rhs.append(R_hat)
    d, R_hat = np.array(ds), np.array(rhs)
    ref_v = np.array([ref_proximity_value(a, b) for a, b in zip(ds, rhs)])
    ref_g = np.array([ref_proximity_gradient(a, b) for a, b in zip(ds, rhs)])
    np.testing.assert_allclose(proximity_objective(d, R_hat), ref_v, rtol=RTOL, atol=0.0)
    np.testing.assert_allclose(proximity_gradient(d, R_hat), ref_g, rtol=RTOL, atol=0.0)
    assert np.sum(ref_v == 0.0) > 50 and np.sum(ref_v > 0.0) > 50
    for a, b in zip(ds[:50], rhs[:50]):
        np.testing.assert_allclose(proximity_objective(a, b), [ref_proximity_value(a, b)], rtol=RTOL, atol=0.0)
        np.testing.assert_allclose(proximity_gradient(a, b)[0], ref_proximity_gradient(a, b), rtol=RTOL, atol=0.0)


# ---------------------------------------------------------------------------------------------
# 3. δ-norm combination and the assembly of avoidance + proximity
# ---------------------------------------------------------------------------------------------


def test_delta_norm_matches_spec():
    rng = np.random.default_rng(20)
    for case in range(200):
        m = int(rng.integers(0, 9))
        values = rng.uniform(0, 1, m) * 10.0 ** rng.uniform(-3, 4, m)
        values[rng.uniform(size=m) < 0.25] = 0.0
        grads = rng.normal(size=(m, 2)) * 10.0 ** rng.uniform(-2, 3, (m, 1))
        gammas = rng.uniform(0, 1, m)
        gammas[rng.uniform(size=m) < 0.15] = 0.0
        if case % 20 == 0:
            values[:] = 0.0          # v_i = 0: gradient must be 0
        vi, gi = delta_norm(values, grads.reshape(m, 2), gammas)
        ref_vi, ref_gi = ref_delta_norm(values, grads, gammas)
        np.testing.assert_allclose(vi, ref_vi, rtol=RTOL, atol=0.0)
        np.testing.assert_allclose(gi, ref_gi, rtol=RTOL,
                                   atol=1e-13 * ref_delta_norm_scale(values, grads, gammas))
        assert np.shape(gi) == (2,)
        if ref_vi == 0.0:
            assert vi == 0.0 and np.all(gi == 0.0)
    # Scalar γ broadcast over the pairs.
    values, grads = rng.uniform(0, 5, 4), rng.normal(size=(4, 2))
    vi, gi = delta_norm(values, grads, 0.3)
    ref_vi, ref_gi = ref_delta_norm(values, grads, [0.3] * 4)
    np.testing.assert_allclose([vi, *gi], [ref_vi, *ref_gi], rtol=RTOL)


def random_avoidance_params(rng):
    R, r, k = random_avoidance_radii(rng)
    return AvoidanceParams(detection_radius_m=R, safety_radius_m=r, inner_factor=k,
                           gamma=float(rng.uniform(0.0, 0.2)) if rng.uniform() > 0.1 else 0.0,
                           enabled=bool(rng.uniform() > 0.15))


def random_proximity_params(rng):
    return ProximityParams(radius_m=float(rng.uniform(0.3, 3.0)),
                           gamma=float(rng.uniform(0.0, 0.2)) if rng.uniform() > 0.1 else 0.0,
                           enabled=bool(rng.uniform() > 0.15))


def random_scene(rng, allow_inside_r):
    """A robot, its controller parameters (with per-peer and per-obstacle overrides), peers, obstacles.

    Offsets are drawn per pair so that every regime occurs (D ≥ R, r < D < R, and, when allowed,
    D ≤ r for the avoidance pairs; inside and beyond R̂ for proximity).
    """
    default_pair = PairParams(random_avoidance_params(rng), random_proximity_params(rng))
    default_obstacle = random_avoidance_params(rng)
    n_robots, n_obstacles = int(rng.integers(0, 5)), int(rng.integers(0, 4))
    robot_pairs = {f"r{j}": PairParams(random_avoidance_params(rng), random_proximity_params(rng))
                   for j in range(n_robots) if rng.uniform() < 0.5}
    obstacles = {f"o{j}": random_avoidance_params(rng) for j in range(n_obstacles) if rng.uniform() < 0.5}
    params = ControllerParams(robot_pair=default_pair, robot_pairs=robot_pairs,
                              obstacle=default_obstacle, obstacles=obstacles)
    x = rng.uniform(-3, 3, 2)
    regimes = REGIMES if allow_inside_r else ("D>=R", "r<D<R")

    def offset(av, prox):
        if prox is not None and rng.uniform() < 0.3:
            D = prox.radius_m * rng.uniform(0.5, 2.0)
        else:
            regime = regimes[rng.integers(len(regimes))]
            D = avoidance_distance(rng, regime, av.detection_radius_m, av.safety_radius_m, av.inner_factor)
        if not allow_inside_r:
            D = max(D, av.safety_radius_m * 1.01)
        return D * random_direction(rng)

    robots = {}
    for j in range(n_robots):
        pair = params.pair(f"r{j}")
        robots[f"r{j}"] = x - offset(pair.avoidance, pair.proximity)
    obst = {}
    for j in range(n_obstacles):
        obst[f"o{j}"] = x - offset(params.obstacle_pair(f"o{j}"), None)
    return x, robots, obst, params


def spec_avoidance_value(d, R, r, k):
    """The spec's v^a (k unused: the spec keeps r in the value)."""
    return ref_avoidance_value(d, R, r)


def ref_scene_terms(x, robots, obstacles, params, value=spec_avoidance_value):
    """The (v_ij, ∇v_ij, γ_ij) of every enabled pair: avoidance + proximity per robot, avoidance per
    obstacle; ``value(d, R, r, k)`` is the avoidance value used."""
    terms = []
    for rid, xj in robots.items():
        pair = params.robot_pairs.get(rid, params.robot_pair)
        d = x - np.asarray(xj, dtype=float)
        av, pr = pair.avoidance, pair.proximity
        if av.enabled:
            terms.append((value(d, av.detection_radius_m, av.safety_radius_m, av.inner_factor),
                          ref_avoidance_gradient(d, av.detection_radius_m, av.safety_radius_m, av.inner_factor),
                          av.gamma))
        if pr.enabled:
            terms.append((ref_proximity_value(d, pr.radius_m), ref_proximity_gradient(d, pr.radius_m), pr.gamma))
    for oid, xo in obstacles.items():
        av = params.obstacles.get(oid, params.obstacle)
        d = x - np.asarray(xo, dtype=float)
        if av.enabled:
            terms.append((value(d, av.detection_radius_m, av.safety_radius_m, av.inner_factor),
                          ref_avoidance_gradient(d, av.detection_radius_m, av.safety_radius_m, av.inner_factor),
                          av.gamma))
    return terms


def ref_avoidance_proximity(x, robots, obstacles, params, value=spec_avoidance_value):
    terms = ref_scene_terms(x, robots, obstacles, params, value)
    vals, grads, gams = [t[0] for t in terms], [t[1] for t in terms], [t[2] for t in terms]
    vi, gi = ref_delta_norm(vals, grads, gams)
    return vi, gi, ref_delta_norm_scale(vals, grads, gams)


def test_avoidance_proximity_assembly_matches_spec_outside_safety_radii():
    rng = np.random.default_rng(30)
    n_nonzero = 0
    for _ in range(150):
        x, robots, obst, params = random_scene(rng, allow_inside_r=False)
        vi, gi = avoidance_proximity(x, robots, obst, params)
        ref_vi, ref_gi, scale = ref_avoidance_proximity(x, robots, obst, params)
        np.testing.assert_allclose(vi, ref_vi, rtol=RTOL, atol=0.0)
        np.testing.assert_allclose(gi, ref_gi, rtol=RTOL, atol=1e-13 * scale)
        n_nonzero += ref_vi > 0
    assert n_nonzero > 50


def test_avoidance_proximity_assembly_matches_spec_with_pairs_inside_r():
    """With pairs inside r (default, spec): those pairs' values are 0, so they push nothing."""
    rng = np.random.default_rng(32)
    for _ in range(100):
        x, robots, obst, params = random_scene(rng, allow_inside_r=True)
        vi, gi = avoidance_proximity(x, robots, obst, params)
        ref_vi, ref_gi, scale = ref_avoidance_proximity(x, robots, obst, params)
        np.testing.assert_allclose(vi, ref_vi, rtol=RTOL, atol=0.0)
        np.testing.assert_allclose(gi, ref_gi, rtol=RTOL, atol=1e-13 * scale)


def _modified(params):
    """The same controller parameters with every avoidance pair's inner_value = "modified"."""
    from dataclasses import replace
    m = lambda av: replace(av, inner_value="modified")  # noqa: E731
    pair = lambda pp: replace(pp, avoidance=m(pp.avoidance))  # noqa: E731
    return replace(params, robot_pair=pair(params.robot_pair), obstacle=m(params.obstacle),
                   robot_pairs={k: pair(v) for k, v in params.robot_pairs.items()},
                   obstacles={k: m(v) for k, v in params.obstacles.items()})


def test_avoidance_proximity_assembly_with_the_modified_inner_value():
    """Option inner_value="modified", pairs inside r: against the reference whose inner value is the
    modified objective, so the push stays."""
    rng = np.random.default_rng(31)
    for _ in range(100):
        x, robots, obst, params = random_scene(rng, allow_inside_r=True)
        params = _modified(params)
        vi, gi = avoidance_proximity(x, robots, obst, params)
        ref_vi, ref_gi, scale = ref_avoidance_proximity(x, robots, obst, params, ref_avoidance_value_modified)
        np.testing.assert_allclose(vi, ref_vi, rtol=RTOL, atol=0.0)
        np.testing.assert_allclose(gi, ref_gi, rtol=RTOL, atol=1e-13 * scale)
    vi, gi = avoidance_proximity(np.array([1.3, 2.0]), {"peer": (1.0, 2.0)}, {}, _modified(ControllerParams()))
    assert vi > 0 and gi[0] < 0  # the pushing direction -grad is away from the peer


def test_avoidance_proximity_assembly_matches_spec_inside_safety_radius():
    params = ControllerParams()
    vi, gi = avoidance_proximity(np.array([1.3, 2.0]), {"peer": (1.0, 2.0)}, {}, params)
    ref_vi, ref_gi, _ = ref_avoidance_proximity(np.array([1.3, 2.0]), {"peer": (1.0, 2.0)}, {}, params)
    np.testing.assert_allclose([vi, *gi], [ref_vi, *ref_gi], rtol=RTOL, atol=1e-12)


def test_avoidance_proximity_with_nothing_around_is_zero():
    vi, gi = avoidance_proximity(np.array([1.0, 1.0]), {}, {}, ControllerParams())
    assert vi == 0.0 and np.all(gi == 0.0)


# ---------------------------------------------------------------------------------------------
# 4. Sensing function
# ---------------------------------------------------------------------------------------------


def test_sensing_and_derivative_match_spec():
    rng = np.random.default_rng(40)
    for _ in range(200):
        params = SensingParams(peak=float(rng.uniform(0.01, 50.0)), radius_m=float(rng.uniform(0.01, 8.0)))
        R2 = params.radius_m ** 2
        p = np.concatenate([[0.0, R2], rng.uniform(0.0, 2.0 * R2, 20)]).reshape(2, 11)
        # atol: R² is R·R here and may be one ulp off the library's R**2 at p = R² exactly.
        M, Rs = params.peak, params.radius_m
        np.testing.assert_allclose(sensing(p, params), ref_sensing(p, M, Rs), rtol=RTOL, atol=1e-14 * M)
        np.testing.assert_allclose(sensing_derivative(p, params), ref_sensing_derivative(p, M, Rs),
                                   rtol=RTOL, atol=1e-14 * M / Rs ** 2)
        assert sensing(0.0, params) == pytest.approx(params.peak, rel=1e-12)     # S(0) = M
        assert sensing(R2, params) == 0.0 and sensing_derivative(R2, params) == 0.0


# ---------------------------------------------------------------------------------------------
# 5. Trapezoid cumulative-map update (full grid and windowed)
# ---------------------------------------------------------------------------------------------


def grid_args(grid):
    return grid.n_rows, grid.n_cols, grid.spacing_m, grid.origin_m[0], grid.origin_m[1]


def test_sensing_on_grid_matches_spec_layout():
    rng = np.random.default_rng(50)
    for _ in range(60):
        grid = random_grid(rng)
        params = random_sensing(rng, grid)
        pos = random_position(rng, grid, params.radius_m)
        ref = ref_sensing_on_grid(*grid_args(grid), pos, params.peak, params.radius_m)
        np.testing.assert_allclose(sensing_full(grid, pos, params), ref, rtol=RTOL, atol=0.0)


def test_map_update_full_and_windowed_match_spec():
    rng = np.random.default_rng(51)
    n_touched = 0
    for _ in range(80):
        grid = random_grid(rng)
        params = random_sensing(rng, grid)
        c_star = float(rng.uniform(1.0, 60.0))
        Q = random_map(rng, grid.shape, c_star)
        prev = random_position(rng, grid, params.radius_m)
        now = prev + rng.normal(0, params.radius_m, 2) if rng.uniform() < 0.7 else random_position(
            rng, grid, params.radius_m)
        dt = float(rng.uniform(0.0, 3.0) if rng.uniform() < 0.9 else 0.0)
        S_prev = ref_sensing_on_grid(*grid_args(grid), prev, params.peak, params.radius_m)
        S_now = ref_sensing_on_grid(*grid_args(grid), now, params.peak, params.radius_m)
        ref = ref_update(Q, S_prev, S_now, dt, c_star)
        n_touched += int(np.any(ref != Q))
        # Whole-grid update.
        np.testing.assert_allclose(update_full(Q, S_prev, S_now, dt, c_star), ref, rtol=1e-12, atol=1e-12 * c_star)
        # Windowed update: the trace remembers the previous footprint.
        trace = SensingTrace(grid, params, prev)
        cmap = CoverageMap(grid, c_star, Q)
        cmap.add(trace.advance(now, dt))
        np.testing.assert_allclose(cmap.values, ref, rtol=1e-12, atol=1e-12 * c_star)
        assert np.all(cmap.values <= c_star)
    assert n_touched > 40


def test_map_update_over_a_trajectory_matches_spec():
    """Many steps from an empty map; no earlier sensing at the first step (S_prev = 0)."""
    rng = np.random.default_rng(52)
    for _ in range(12):
        grid = random_grid(rng)
        params = random_sensing(rng, grid)
        c_star = float(rng.uniform(1.0, 60.0))
        trace = SensingTrace(grid, params)
        cmap = CoverageMap(grid, c_star)
        Q = np.zeros(grid.shape)
        S_prev = np.zeros(grid.shape)
        pos = random_position(rng, grid, 0.0)
        for _ in range(25):
            pos = pos + rng.normal(0, 0.7 * params.radius_m, 2) if rng.uniform() < 0.85 else random_position(
                rng, grid, params.radius_m)
            dt = float(rng.uniform(0.0, 2.0))
            S_now = ref_sensing_on_grid(*grid_args(grid), pos, params.peak, params.radius_m)
            Q = ref_update(Q, S_prev, S_now, dt, c_star)
            S_prev = S_now
            cmap.add(trace.advance(pos, dt))
            np.testing.assert_allclose(cmap.values, Q, rtol=1e-11, atol=1e-11 * c_star)


def test_global_map_accumulates_everyones_sensing():
    """Q ← min(Q + Σ_robots ½(S_prev + S)Δt, C*) for several robots with different sensing."""
    rng = np.random.default_rng(53)
    for _ in range(8):
        grid = random_grid(rng)
        c_star = float(rng.uniform(1.0, 60.0))
        sens = {rid: random_sensing(rng, grid) for rid in ("a", "b", "c")[:int(rng.integers(1, 4))]}
        glob = GlobalCoverage(grid, c_star, sens)
        Q = np.zeros(grid.shape)
        S_prev = {rid: np.zeros(grid.shape) for rid in sens}
        pos = {rid: random_position(rng, grid, 0.0) for rid in sens}
        for _ in range(15):
            dt = float(rng.uniform(0.0, 2.0))
            inc = np.zeros(grid.shape)
            for rid, p in sens.items():
                pos[rid] = pos[rid] + rng.normal(0, p.radius_m, 2)
                S_now = ref_sensing_on_grid(*grid_args(grid), pos[rid], p.peak, p.radius_m)
                inc += 0.5 * (S_prev[rid] + S_now) * dt
                S_prev[rid] = S_now
            Q = np.minimum(Q + inc, c_star)
            glob.advance(pos, dt)
            np.testing.assert_allclose(glob.map.values, Q, rtol=1e-11, atol=1e-11 * c_star)
            np.testing.assert_allclose(glob.error(), ref_coverage_error(Q, grid.spacing_m, c_star), rtol=1e-9)


# ---------------------------------------------------------------------------------------------
# 6. Normalised coverage error
# ---------------------------------------------------------------------------------------------


def test_coverage_error_matches_spec():
    rng = np.random.default_rng(60)
    for _ in range(100):
        grid = random_grid(rng)
        c_star = float(rng.uniform(0.5, 80.0))
        Q = random_map(rng, grid.shape, c_star, allow_over=True)
        ref = ref_coverage_error(Q, grid.spacing_m, c_star)
        np.testing.assert_allclose(coverage_error(Q, grid, c_star), ref, rtol=1e-12, atol=1e-15)
        Qc = np.minimum(Q, c_star)
        np.testing.assert_allclose(CoverageMap(grid, c_star, Qc).error(),
                                   ref_coverage_error(Qc, grid.spacing_m, c_star), rtol=1e-12, atol=1e-15)
        # 1 on an empty map, 0 on a full one.
        assert coverage_error(np.zeros(grid.shape), grid, c_star) == pytest.approx(1.0, rel=1e-12)
        assert ref_coverage_error(np.zeros(grid.shape), grid.spacing_m, c_star) == pytest.approx(1.0, rel=1e-12)
        assert coverage_error(np.full(grid.shape, c_star), grid, c_star) == 0.0
        assert CoverageMap(grid, c_star).error() == pytest.approx(1.0, rel=1e-12)


def test_coverage_error_with_preference_is_the_phi_weighted_mean():
    """Not in the spec's error formula: the library's documented extension ∬ gap³ φ / (C*³ ∬ φ)."""
    rng = np.random.default_rng(61)
    for _ in range(40):
        grid = random_grid(rng)
        c_star = float(rng.uniform(0.5, 80.0))
        Q = random_map(rng, grid.shape, c_star)
        phi = rng.uniform(0.0, 3.0, grid.shape)
        ref = ref_trapezoid_2d(np.maximum(0.0, c_star - Q) ** 3 * phi, grid.spacing_m) / (
            c_star ** 3 * ref_trapezoid_2d(phi, grid.spacing_m))
        np.testing.assert_allclose(coverage_error(Q, grid, c_star, phi), ref, rtol=1e-12)
        np.testing.assert_allclose(coverage_error(Q, grid, c_star, np.ones(grid.shape)),
                                   ref_coverage_error(Q, grid.spacing_m, c_star), rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# 7. Coverage gradient (T 13)
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("with_preference", [False, True], ids=["phi=1", "phi=random"])
def test_coverage_gradient_matches_spec(with_preference):
    rng = np.random.default_rng(70 + with_preference)
    n_nonzero = 0
    for case in range(100):
        grid = random_grid(rng)
        params = random_sensing(rng, grid)
        c_star = float(rng.uniform(1.0, 60.0))
        Q = random_map(rng, grid.shape, c_star)
        phi = rng.uniform(0.0, 3.0, grid.shape) if with_preference else None
        pos = random_position(rng, grid, 1.2 * params.radius_m)
        if case % 25 == 0:   # well off the grid: nothing sensed, no gradient
            x0, y0, x1, y1 = grid_extent(grid)
            pos = np.array([x1 + 2.0 * params.radius_m, y0 - 3.0 * params.radius_m])
        ref, scale = ref_coverage_gradient(Q, *grid_args(grid), pos, params.peak, params.radius_m, c_star, phi)
        atol = 1e-12 * scale
        np.testing.assert_allclose(coverage_gradient_full(Q, grid, pos, params, c_star, phi), ref,
                                   rtol=RTOL, atol=atol)
        fp = footprint(grid, pos, params)
        np.testing.assert_allclose(coverage_gradient(Q, fp, grid, c_star, phi), ref, rtol=RTOL, atol=atol)
        np.testing.assert_allclose(CoverageMap(grid, c_star, Q).gradient(fp, phi), ref, rtol=RTOL, atol=atol)
        n_nonzero += bool(np.any(ref != 0.0))
        if scale == 0.0:
            assert np.all(coverage_gradient(Q, fp, grid, c_star, phi) == 0.0)
    assert n_nonzero > 60


def test_coverage_gradient_ignores_over_covered_nodes():
    """h'(C* − Q) = 3 max(0, C* − Q)²: nodes above C* (possible in a raw array) weigh nothing."""
    rng = np.random.default_rng(72)
    for _ in range(30):
        grid = random_grid(rng)
        params = random_sensing(rng, grid)
        c_star = float(rng.uniform(1.0, 60.0))
        Q = random_map(rng, grid.shape, c_star, allow_over=True)
        pos = random_position(rng, grid, 0.5 * params.radius_m)
        ref, scale = ref_coverage_gradient(Q, *grid_args(grid), pos, params.peak, params.radius_m, c_star)
        fp = footprint(grid, pos, params)
        np.testing.assert_allclose(coverage_gradient(Q, fp, grid, c_star), ref, rtol=RTOL, atol=1e-12 * scale)
        np.testing.assert_allclose(coverage_gradient_full(Q, grid, pos, params, c_star), ref,
                                   rtol=RTOL, atol=1e-12 * scale)


def test_coverage_gradient_on_thesis_grid_empty_and_full_maps():
    """The thesis grid (160 × 160, 0.03125 m), empty and full maps; on a full map a_i = 0 exactly."""
    rng = np.random.default_rng(73)
    params = SensingParams()
    for _ in range(10):
        pos = rng.uniform(-0.3, 5.3, 2)
        for Q in (np.zeros(THESIS_GRID.shape), np.full(THESIS_GRID.shape, 40.0)):
            ref, scale = ref_coverage_gradient(Q, *grid_args(THESIS_GRID), pos, 12.0, 0.25, 40.0)
            fp = footprint(THESIS_GRID, pos, params)
            np.testing.assert_allclose(coverage_gradient(Q, fp, THESIS_GRID, 40.0), ref, rtol=RTOL,
                                       atol=1e-12 * scale)
        assert np.all(coverage_gradient(np.full(THESIS_GRID.shape, 40.0), fp, THESIS_GRID, 40.0) == 0.0)


# ---------------------------------------------------------------------------------------------
# 8. Unicycle law (default heading: resultant)
# ---------------------------------------------------------------------------------------------


def test_unicycle_command_matches_spec():
    rng = np.random.default_rng(80)
    for case in range(200):
        if case % 2:
            gains = UnicycleGains()
        else:
            gains = UnicycleGains(k_hat=float(rng.uniform(0.1, 5.0)), k_c=float(10.0 ** rng.uniform(-6, -2)),
                                  k_omega=float(rng.uniform(0.1, 5.0)))
        theta = float(rng.uniform(-12.0, 12.0))
        b_ap = rng.normal(size=2) * 10.0 ** rng.uniform(-3, 2)
        b_c = rng.normal(size=2) * 10.0 ** rng.uniform(0, 5)
        if case % 10 == 3:
            b_ap = np.zeros(2)
        if case % 10 == 7:
            b_c = np.zeros(2)
        u1, u2 = unicycle_command(theta, b_ap, b_c, gains)
        ref_u1, ref_u2 = ref_unicycle(theta, b_ap, b_c, gains.k_hat, gains.k_c, gains.k_omega)
        scale = gains.k_hat * np.abs(b_ap).sum() + gains.k_c * np.abs(b_c).sum()
        np.testing.assert_allclose(u1, ref_u1, rtol=RTOL, atol=1e-13 * scale)
        np.testing.assert_allclose(u2, ref_u2, rtol=RTOL, atol=1e-12 * gains.k_omega)
        assert -math.pi * gains.k_omega <= u2 <= math.pi * gains.k_omega


def test_unicycle_zero_resultant_gives_no_motion():
    """φ is undefined when −k̂ b^ap + k^c b^c = 0; the library keeps the heading (no turn)."""
    gains = UnicycleGains()
    assert tuple(unicycle_command(0.7, np.zeros(2), np.zeros(2), gains)) == (0.0, 0.0)
    b_c = np.array([3.0, -4.0])
    u1, u2 = unicycle_command(-2.0, gains.k_c / gains.k_hat * b_c, b_c, gains)
    assert abs(u1) < 1e-15 and abs(u2) < 1e-12


@pytest.mark.parametrize("theta, b_ap", [(0.0, (1.0, 0.0)), (math.pi, (-1.0, 0.0))])
def test_unicycle_half_turn_wraps_into_spec_range(theta, b_ap):
    u1, u2 = unicycle_command(theta, np.array(b_ap), np.zeros(2), UnicycleGains())
    ref_u1, ref_u2 = ref_unicycle(theta, b_ap, (0.0, 0.0), 1.25, 1.5e-4, 1.0)
    assert ref_u2 == pytest.approx(math.pi)
    np.testing.assert_allclose([u1, u2], [ref_u1, ref_u2], rtol=RTOL, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# All together: one robot's controller over random steps
# ---------------------------------------------------------------------------------------------


def test_controller_steps_match_the_composed_reference():
    """Own-map trapezoid update, max-merge of peers within R̂, ∇v_i, a_i on the merged map, command."""
    rng = np.random.default_rng(90)
    for _ in range(4):
        grid = Grid(n_rows=int(rng.integers(20, 60)), n_cols=int(rng.integers(20, 60)),
                    spacing_m=float(rng.uniform(0.04, 0.1)), origin_m=(0.0, 0.0))
        sens = random_sensing(rng, grid)
        c_star = float(rng.uniform(5.0, 60.0))
        _, robots, obst, base = random_scene(rng, allow_inside_r=False)
        params = ControllerParams(sensing=sens, c_star=c_star,
                                  gains=UnicycleGains(k_hat=1.25, k_c=float(rng.uniform(1e-5, 1e-3)), k_omega=0.8),
                                  robot_pair=base.robot_pair, robot_pairs=base.robot_pairs,
                                  obstacle=base.obstacle, obstacles=base.obstacles)
        phi = rng.uniform(0.5, 2.0, grid.shape) if rng.uniform() < 0.5 else None
        ctrl = CoverageController("me", params, grid, phi)
        Q = np.zeros(grid.shape)
        S_prev = np.zeros(grid.shape)
        x0, y0, x1, y1 = grid_extent(grid)
        pose = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi)])
        for _ in range(15):
            pose = pose + np.concatenate([rng.normal(0, 0.5 * sens.radius_m, 2), rng.normal(0, 0.5, 1)])
            dt = float(rng.uniform(0.01, 1.0))
            x = pose[:2]
            # Peers and obstacles placed around the robot, never inside a safety radius.
            robots = {}
            for rid in [f"r{j}" for j in range(int(rng.integers(0, 4)))]:
                pair = params.pair(rid)
                while True:
                    xj = x + rng.uniform(-4.0, 4.0, 2)
                    if np.linalg.norm(x - xj) > 1.01 * pair.avoidance.safety_radius_m:
                        break
                robots[rid] = xj
            obst = {}
            for oid in [f"o{j}" for j in range(int(rng.integers(0, 3)))]:
                av = params.obstacle_pair(oid)
                while True:
                    xo = x + rng.uniform(-3.0, 3.0, 2)
                    if np.linalg.norm(x - xo) > 1.01 * av.safety_radius_m:
                        break
                obst[oid] = xo
            peer_maps = {rid: CoverageMap(grid, c_star, random_map(rng, grid.shape, c_star))
                         for rid in robots if rng.uniform() < 0.7}
            peer_copies = {rid: m.values.copy() for rid, m in peer_maps.items()}
            # Reference.
            S_now = ref_sensing_on_grid(*grid_args(grid), x, sens.peak, sens.radius_m)
            Q = ref_update(Q, S_prev, S_now, dt, c_star)
            S_prev = S_now
            merged = []
            for rid, values in peer_copies.items():
                if math.dist(x, robots[rid]) <= params.pair(rid).proximity.radius_m:
                    Q = np.maximum(Q, values)
                    merged.append(rid)
            ref_vi, ref_bap, scale_ap = ref_avoidance_proximity(x, robots, obst, params)
            ref_bc, scale_c = ref_coverage_gradient(Q, *grid_args(grid), x, sens.peak, sens.radius_m, c_star, phi)
            g = params.gains
            ref_u1, ref_u2 = (0.0, 0.0) if not (np.any(ref_bap) or np.any(ref_bc)) else ref_unicycle(
                float(pose[2]), ref_bap, ref_bc, g.k_hat, g.k_c, g.k_omega)
            # Library.
            cmd = ctrl.step(pose, dt, robots, obst, peer_maps)
            last = ctrl.last
            np.testing.assert_allclose(ctrl.map.values, Q, rtol=1e-11, atol=1e-11 * c_star)
            assert sorted(last.merged) == sorted(merged)
            np.testing.assert_allclose(last.objective, ref_vi, rtol=RTOL, atol=0.0)
            np.testing.assert_allclose(last.b_ap, ref_bap, rtol=RTOL, atol=1e-13 * scale_ap)
            np.testing.assert_allclose(last.b_c, ref_bc, rtol=1e-8, atol=1e-11 * scale_c)
            u_scale = g.k_hat * np.abs(ref_bap).sum() + g.k_c * np.abs(ref_bc).sum()
            np.testing.assert_allclose(cmd.speed_mps, ref_u1, rtol=1e-8, atol=1e-11 * u_scale)
            np.testing.assert_allclose(cmd.yaw_rate_radps, ref_u2, rtol=1e-8, atol=1e-9)
            for rid, m in peer_maps.items():
                np.testing.assert_array_equal(m.values, peer_copies[rid])    # peers' maps untouched
