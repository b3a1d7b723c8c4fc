"""Coverage maps: windowed update vs the whole-grid reference, error, merge, gradient (T 13)."""

import numpy as np
import pytest

from testbed.coverage import (
    THESIS_GRID,
    CoverageMap,
    GlobalCoverage,
    Grid,
    SensingParams,
    SensingTrace,
    coverage_error,
    coverage_gradient,
    coverage_gradient_full,
    coverage_rate_full,
    footprint,
    sensing_full,
    update_full,
)

C_STAR = 40.0


def trajectory(rng, steps, low=-0.6, high=5.6):
    """Mixed small steps and jumps over (and beyond) the thesis domain, with border visits."""
    points = []
    p = rng.uniform(0, 5, 2)
    border = [np.array([0.0, 2.0]), np.array([4.96875, 4.96875]), np.array([-0.2, 0.1]),
              np.array([5.1, 2.5]), np.array([2.5, -0.24]), np.array([-0.3, -0.3])]
    for k in range(steps):
        u = rng.uniform()
        if u < 0.15:
            p = rng.uniform(low, high, 2)                       # a jump (windows do not overlap)
        elif u < 0.25:
            p = border[rng.integers(len(border))] + rng.normal(0, 0.03, 2)
        else:
            p = p + rng.normal(0, 0.05, 2)                      # overlapping windows
        points.append(p.copy())
    return points


@pytest.mark.parametrize("radius", [0.25, 0.4])
def test_windowed_update_equals_full_grid_reference(radius):
    rng = np.random.default_rng(int(radius * 100))
    params = SensingParams(peak=rng.uniform(5, 20), radius_m=radius)
    trace = SensingTrace(THESIS_GRID, params)
    cmap = CoverageMap(THESIS_GRID, C_STAR)
    q_ref = np.zeros(THESIS_GRID.shape)
    s_prev = np.zeros(THESIS_GRID.shape)
    capped = False
    for p in trajectory(rng, 300):
        dt = rng.uniform(0.0, 0.8)
        cmap.add(trace.advance(p, dt))
        s_now = sensing_full(THESIS_GRID, p, params)
        q_ref = update_full(q_ref, s_prev, s_now, dt, C_STAR)
        s_prev = s_now
        np.testing.assert_allclose(cmap.values, q_ref, rtol=1e-12, atol=1e-12)
        capped |= bool(np.any(q_ref == C_STAR))
    assert capped, "the trajectory should reach the cap somewhere"
    assert np.max(cmap.values) <= C_STAR


def test_seeded_trace_counts_the_initial_sensing():
    params = SensingParams()
    start, end = np.array([1.0, 1.0]), np.array([1.1, 1.05])
    cmap = CoverageMap(THESIS_GRID, C_STAR)
    cmap.add(SensingTrace(THESIS_GRID, params, position_m=start).advance(end, 0.5))
    expected = update_full(np.zeros(THESIS_GRID.shape), sensing_full(THESIS_GRID, start, params),
                           sensing_full(THESIS_GRID, end, params), 0.5, C_STAR)
    np.testing.assert_allclose(cmap.values, expected, rtol=1e-12, atol=1e-14)
    unseeded = CoverageMap(THESIS_GRID, C_STAR)
    unseeded.add(SensingTrace(THESIS_GRID, params).advance(end, 0.5))
    np.testing.assert_allclose(unseeded.values, 0.25 * sensing_full(THESIS_GRID, end, params),
                               rtol=1e-12)


def test_window_holds_all_of_the_sensing():
    rng = np.random.default_rng(2)
    params = SensingParams(radius_m=0.3)
    for p in rng.uniform(-0.5, 5.5, (50, 2)):
        fp = footprint(THESIS_GRID, p, params)
        full = sensing_full(THESIS_GRID, p, params)
        outside = full.copy()
        if not fp.window.empty:
            np.testing.assert_allclose(fp.sensing, full[fp.window.index], rtol=1e-14)
            outside[fp.window.index] = 0.0
        assert np.all(outside == 0.0)
    far = footprint(THESIS_GRID, (9.0, -4.0), params)
    assert far.window.empty and far.sensing.size == 0


def test_error_is_one_on_empty_and_zero_on_full_maps():
    grid = THESIS_GRID
    assert coverage_error(np.zeros(grid.shape), grid, C_STAR) == pytest.approx(1.0, abs=1e-14)
    assert coverage_error(np.full(grid.shape, C_STAR), grid, C_STAR) == 0.0
    # Half the desired coverage everywhere: (1/2)^3.
    assert coverage_error(np.full(grid.shape, C_STAR / 2), grid, C_STAR) == pytest.approx(0.125)
    phi = np.random.default_rng(0).uniform(0, 2, grid.shape)
    assert coverage_error(np.zeros(grid.shape), grid, C_STAR, phi) == pytest.approx(1.0)


def test_error_weights_the_border_by_the_trapezoid():
    grid = Grid(n_rows=3, n_cols=3, spacing_m=1.0)
    q = np.full(grid.shape, C_STAR)
    q[0, 0] = 0.0      # a corner node: weight 1/4 of an interior node; area 2 x 2 = 4
    assert coverage_error(q, grid, C_STAR) == pytest.approx(0.25 / 4)
    q = np.full(grid.shape, C_STAR)
    q[1, 1] = 0.0      # the interior node: weight 1
    assert coverage_error(q, grid, C_STAR) == pytest.approx(1.0 / 4)


def test_merge_is_cellwise_maximum_and_leaves_the_peer_alone():
    rng = np.random.default_rng(4)
    a_vals = rng.uniform(0, C_STAR, THESIS_GRID.shape)
    b_vals = rng.uniform(0, C_STAR, THESIS_GRID.shape)
    a = CoverageMap(THESIS_GRID, C_STAR, a_vals)
    b = CoverageMap(THESIS_GRID, C_STAR, b_vals)
    a.merge_max(b)
    np.testing.assert_array_equal(a.values, np.maximum(a_vals, b_vals))
    np.testing.assert_array_equal(b.values, b_vals)
    b.merge_max(CoverageMap(THESIS_GRID, C_STAR, a_vals))
    np.testing.assert_array_equal(a.values, b.values)          # commutative
    before = a.values.copy()
    a.merge_max(a.copy())
    np.testing.assert_array_equal(a.values, before)            # idempotent


def test_global_map_accumulates_everyone():
    rng = np.random.default_rng(6)
    sensing = {1: SensingParams(), 2: SensingParams(peak=4.0, radius_m=0.5)}
    glob = GlobalCoverage(THESIS_GRID, C_STAR, sensing)
    q_ref = np.zeros(THESIS_GRID.shape)
    prev = {rid: np.zeros(THESIS_GRID.shape) for rid in sensing}
    for _ in range(30):
        positions = {1: rng.uniform(0, 5, 2), 2: rng.uniform(0, 5, 2)}
        glob.advance(positions, 0.7)
        inc = np.zeros(THESIS_GRID.shape)
        for rid, pos in positions.items():
            now = sensing_full(THESIS_GRID, pos, sensing[rid])
            inc += 0.5 * (prev[rid] + now) * 0.7
            prev[rid] = now
        q_ref = np.minimum(q_ref + inc, C_STAR)
    np.testing.assert_allclose(glob.map.values, q_ref, rtol=1e-12, atol=1e-12)
    assert glob.error() == pytest.approx(coverage_error(q_ref, THESIS_GRID, C_STAR))
    assert glob.error() < 1.0


def random_map(rng, grid):
    """Partly covered, partly capped coverage with structure on the sensing scale."""
    q = rng.uniform(0, 1.3 * C_STAR, grid.shape)
    return np.minimum(q, C_STAR)


def test_windowed_gradient_equals_full_grid_reference():
    rng = np.random.default_rng(9)
    params = SensingParams(peak=12.0, radius_m=0.25)
    q = random_map(rng, THESIS_GRID)
    phi = rng.uniform(0, 2, THESIS_GRID.shape)
    points = list(rng.uniform(-0.3, 5.3, (40, 2))) + [np.array([0.0, 0.0]), np.array([4.96875, 2.0]),
                                                      np.array([5.2, 5.2])]
    for p in points:
        fp = footprint(THESIS_GRID, p, params)
        for pref in (None, phi):
            np.testing.assert_allclose(
                coverage_gradient(q, fp, THESIS_GRID, C_STAR, pref),
                coverage_gradient_full(q, THESIS_GRID, p, params, C_STAR, pref),
                rtol=1e-10, atol=1e-9)


def test_coverage_gradient_is_the_gradient_of_the_coverage_rate():
    """a_i (T 13) = d/dx_i of rho_i = integral h'(C* - Q) S_i(|x_i - x|^2) phi, at fixed Q."""
    rng = np.random.default_rng(10)
    grid = Grid(n_rows=40, n_cols=40, spacing_m=0.05)
    params = SensingParams(peak=7.0, radius_m=0.3)
    q = random_map(rng, grid)
    phi = rng.uniform(0, 2, grid.shape)
    for p in list(rng.uniform(0.0, 1.95, (15, 2))) + [np.array([0.05, 1.0]), np.array([1.9, 1.93])]:
        for pref in (None, phi):
            a = coverage_gradient(q, footprint(grid, p, params), grid, C_STAR, pref)
            h = 1e-6
            fd = np.array([
                (coverage_rate_full(q, grid, p + e, params, C_STAR, pref)
                 - coverage_rate_full(q, grid, p - e, params, C_STAR, pref)) / (2 * h)
                for e in (np.array([h, 0.0]), np.array([0.0, h]))])
            np.testing.assert_allclose(a, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_coverage_rate_is_minus_the_error_rate():
    """rho_i = -dE/dt, E = integral max(0, C* - Q)^3 phi, while nothing is capped."""
    rng = np.random.default_rng(12)
    grid = Grid(n_rows=40, n_cols=40, spacing_m=0.05)
    params = SensingParams(peak=7.0, radius_m=0.3)
    q = rng.uniform(0, 0.8 * C_STAR, grid.shape)
    p = np.array([1.0, 0.9])
    s = sensing_full(grid, p, params)
    h = 1e-4

    def unnormalised_error(values):
        return coverage_error(values, grid, C_STAR) * C_STAR ** 3 * grid.area_m2

    de_dt = (unnormalised_error(q + s * h) - unnormalised_error(q - s * h)) / (2 * h)
    assert coverage_rate_full(q, grid, p, params, C_STAR) == pytest.approx(-de_dt, rel=1e-7)


def test_coverage_gradient_points_to_the_uncovered_side():
    q = np.zeros(THESIS_GRID.shape)
    q[:, THESIS_GRID.x_m < 2.5] = C_STAR                        # the left half is done
    params = SensingParams()
    a = coverage_gradient(q, footprint(THESIS_GRID, (2.5, 2.5), params), THESIS_GRID, C_STAR)
    assert a[0] > 0 and abs(a[1]) < 1e-9 * a[0]
    assert np.all(coverage_gradient(np.full(THESIS_GRID.shape, C_STAR),
                                    footprint(THESIS_GRID, (2.5, 2.5), params),
                                    THESIS_GRID, C_STAR) == 0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: Grid(n_rows=1), "n_rows must be an integer >= 2"),
        (lambda: Grid(spacing_m=0.0), "spacing_m must be a finite number > 0"),
        (lambda: CoverageMap(THESIS_GRID, -1.0), "c_star must be a finite number > 0"),
        (lambda: CoverageMap(THESIS_GRID, 40.0, np.zeros((3, 3))), r"values must have shape \(160, 160\)"),
        (lambda: CoverageMap(THESIS_GRID, 40.0, np.full(THESIS_GRID.shape, 41.0)),
         r"values must lie in \[0, c_star"),
        (lambda: CoverageMap(THESIS_GRID, 40.0).merge_max(CoverageMap(THESIS_GRID, 30.0)),
         "maps differ in grid or c_star"),
        (lambda: SensingTrace(THESIS_GRID, SensingParams()).advance((1.0, 1.0), -0.1),
         "dt_s must be a finite number >= 0"),
        (lambda: footprint(THESIS_GRID, (float("nan"), 1.0), SensingParams()), "position must be finite"),
        (lambda: footprint(THESIS_GRID, (1.0, 2.0, 3.0), SensingParams()), "position must be two numbers"),
        (lambda: SensingParams(radius_m=0.0), "radius_m must be a finite number > 0"),
        (lambda: coverage_error(np.zeros((160, 160)), THESIS_GRID, 40.0, -np.ones((160, 160))),
         "preference must be >= 0"),
        (lambda: GlobalCoverage(THESIS_GRID, 40.0, {1: SensingParams()}).advance({2: (0, 0)}, 0.1),
         r"missing \['1'\], unknown \['2'\]"),
    ],
)
def test_bad_arguments(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_windowed_errors_are_the_full_sums_to_the_bit():
    # The monitor's per-tick error, kept per window, against the whole-map formula: equal, not close.
    from testbed.coverage.maps import WindowedErrors, coverage_errors
    rng = np.random.default_rng(3)
    w = THESIS_GRID.weights_m2
    reach = rng.random(THESIS_GRID.shape) > 0.2
    weightings = [(w, float(w.sum())), (w * reach, float((w * reach).sum())), (w, 25.0)]
    sensing = {k: SensingParams(radius_m=0.25 + 0.25 * k) for k in range(3)}
    glob = GlobalCoverage(THESIS_GRID, C_STAR, sensing)
    kept = WindowedErrors(glob.map.values, C_STAR, weightings)
    pos = {k: rng.uniform(-0.3, 5.3, 2) for k in sensing}  # some footprints partly or wholly off the grid
    for _ in range(300):
        pos = {k: p + rng.normal(0, 0.05, 2) for k, p in pos.items()}
        kept.update(glob.map.values, glob.advance(pos, 0.5))
        assert kept.errors() == coverage_errors(glob.map.values, C_STAR, weightings)
    assert 0.0 < kept.errors()[0] < 1.0
