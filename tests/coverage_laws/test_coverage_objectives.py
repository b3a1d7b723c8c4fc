"""Avoidance, proximity and δ-norm objectives: hand values and finite-difference gradients."""

import math

import numpy as np
import pytest

from testbed.coverage import (
    AvoidanceParams,
    ControllerParams,
    PairParams,
    ProximityParams,
    avoidance_gradient,
    avoidance_objective,
    avoidance_proximity,
    delta_norm,
    proximity_gradient,
    proximity_objective,
)


def central_difference(f, x, h=1e-6):
    """Central finite-difference gradient of scalar ``f`` at ``x`` (2,)."""
    x = np.asarray(x, dtype=float)
    grad = np.zeros(2)
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        grad[axis] = (f(x + step) - f(x - step)) / (2 * h)
    return grad


def random_offset(rng, distance):
    angle = rng.uniform(-math.pi, math.pi)
    return distance * np.array([math.cos(angle), math.sin(angle)])


# (regime name, D as a function of (R, r, k)) -- a margin keeps FD away from the kinks.
REGIMES = {
    "outside_R": lambda rng, R, r, k: rng.uniform(R + 0.01, R + 1.0),
    "between_r_R": lambda rng, R, r, k: rng.uniform(r + 0.05 * (R - r), R - 0.01),
    "inside_r": lambda rng, R, r, k: rng.uniform(k * r + 0.2 * (r - k * r), r - 0.01),
}


@pytest.mark.parametrize("regime", sorted(REGIMES))
def test_avoidance_gradient_matches_finite_differences(regime):
    rng = np.random.default_rng(11)
    for _ in range(25):
        R = rng.uniform(0.5, 2.0)
        r = rng.uniform(0.2, 0.8) * R
        k = rng.uniform(0.1, 0.6)
        xj = rng.uniform(-2, 2, 2)
        xi = xj + random_offset(rng, REGIMES[regime](rng, R, r, k))
        grad = avoidance_gradient(xi - xj, R, r, k)[0]
        # Inside r the modified gradient (T 18) is the gradient of the modified value only.
        fd = central_difference(lambda x: avoidance_objective(x - xj, R, r, k, inner_value="modified")[0], xi, h=1e-7)
        np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-9)
        if regime == "outside_R":
            assert np.all(grad == 0) and avoidance_objective(xi - xj, R, r, k)[0] == 0
        else:
            # The descent direction -grad pushes x_i away from x_j.
            assert np.dot(-grad, xi - xj) > 0


def test_avoidance_hand_values():
    # D = 0.75, R = 1, r = 0.5: ((0.5625 - 1) / (0.5625 - 0.25))^2 = (-1.4)^2.
    d = np.array([[0.75, 0.0], [0.0, 0.3], [1.2, 0.0]])
    values = avoidance_objective(d, 1.0, 0.5, 0.2)
    # D = 0.3 <= r: (T 2) as written, min(0, positive)^2 = 0 (the thesis's value) ...
    np.testing.assert_allclose(values, [1.96, 0.0, 0.0])
    # ... or, modified, r replaced by k r = 0.1: ((0.09 - 1) / (0.09 - 0.01))^2 = (-11.375)^2.
    np.testing.assert_allclose(avoidance_objective(d, 1.0, 0.5, 0.2, inner_value="modified"), [1.96, 11.375 ** 2, 0.0])
    with pytest.raises(ValueError, match="inner_value"):
        avoidance_objective(d, 1.0, 0.5, 0.2, inner_value="kr")
    grads = avoidance_gradient(d, 1.0, 0.5, 0.2)
    # 4 (R^2 - r^2)(D^2 - R^2)/(D^2 - r^2)^3 d
    np.testing.assert_allclose(grads[0], [4 * 0.75 * -0.4375 / 0.3125 ** 3 * 0.75, 0.0])
    np.testing.assert_allclose(grads[1], [0.0, 4 * 0.99 * -0.91 / 0.08 ** 3 * 0.3])
    np.testing.assert_array_equal(grads[2], [0.0, 0.0])


def test_avoidance_per_pair_radii_vectorised():
    rng = np.random.default_rng(3)
    d = rng.uniform(-1, 1, (6, 2))
    R = rng.uniform(1.0, 1.5, 6)
    r = rng.uniform(0.2, 0.5, 6)
    together = avoidance_gradient(d, R, r, 0.2)
    one_by_one = np.vstack([avoidance_gradient(d[i], R[i], r[i], 0.2) for i in range(6)])
    np.testing.assert_allclose(together, one_by_one)


def test_proximity_gradient_matches_finite_differences():
    rng = np.random.default_rng(5)
    for _ in range(40):
        R_hat = rng.uniform(0.5, 3.0)
        xj = rng.uniform(-3, 3, 2)
        xi = xj + random_offset(rng, rng.uniform(0.0, 2.5 * R_hat))
        grad = proximity_gradient(xi - xj, R_hat)[0]
        fd = central_difference(lambda x: proximity_objective(x - xj, R_hat)[0], xi)
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-6)


def test_proximity_hand_values():
    d = np.array([[4.0, 0.0], [1.0, 1.0]])
    np.testing.assert_allclose(proximity_objective(d, 3.0), [49.0, 0.0])
    np.testing.assert_allclose(proximity_gradient(d, 3.0), [[112.0, 0.0], [0.0, 0.0]])


@pytest.mark.parametrize("delta", [2.0, 3.0])
def test_delta_norm_gradient_matches_finite_differences(delta):
    rng = np.random.default_rng(int(delta))
    for _ in range(20):
        others = rng.uniform(0, 4, (3, 2))
        R_hat = rng.uniform(0.3, 1.0, 3)
        gamma_a = rng.uniform(0.01, 0.1, 3)
        gamma_p = rng.uniform(0.01, 0.1, 3)
        # Place x_i in the avoidance band of the first other robot, so every term can be live.
        xi = others[0] + random_offset(rng, rng.uniform(0.6, 0.95))

        def parts(x):
            d = x - others
            values = np.concatenate([avoidance_objective(d, 1.0, 0.5), proximity_objective(d, R_hat)])
            grads = np.vstack([avoidance_gradient(d, 1.0, 0.5), proximity_gradient(d, R_hat)])
            return values, grads

        gammas = np.concatenate([gamma_a, gamma_p])
        values, grads = parts(xi)
        v, g = delta_norm(values, grads, gammas, delta)
        fd = central_difference(lambda x: delta_norm(*parts(x), gammas, delta)[0], xi)
        assert v > 0
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-9)


def test_delta_norm_single_term_and_zero():
    v, g = delta_norm([2.0], [[3.0, -1.0]], [0.5])
    assert v == pytest.approx(1.0)
    np.testing.assert_allclose(g, [1.5, -0.5])
    v, g = delta_norm([0.0, 0.0], [[1.0, 2.0], [3.0, 4.0]], [1.0, 1.0])
    assert v == 0.0 and np.all(g == 0.0)
    v, g = delta_norm([], np.zeros((0, 2)), [])
    assert v == 0.0 and np.all(g == 0.0)


def test_avoidance_proximity_assembly_matches_finite_differences():
    rng = np.random.default_rng(8)
    params = ControllerParams(
        robot_pairs={
            "b": PairParams(AvoidanceParams(1.2, 0.4, 0.3, 0.05), ProximityParams(0.8, 0.1)),
            "c": PairParams(AvoidanceParams(enabled=False), ProximityParams(1.0, 0.2)),
            "d": PairParams(AvoidanceParams(), ProximityParams(enabled=False)),
        },
        obstacles={"o2": AvoidanceParams(0.9, 0.3, 0.2, 0.5)},
    )
    for _ in range(20):
        xi = rng.uniform(1, 3, 2)
        robots = {name: xi + random_offset(rng, rng.uniform(0.55, 1.6)) for name in "abcd"}
        obstacles = {name: xi + random_offset(rng, rng.uniform(0.35, 1.1)) for name in ("o1", "o2")}
        v, g = avoidance_proximity(xi, robots, obstacles, params)
        fd = central_difference(lambda x: avoidance_proximity(x, robots, obstacles, params)[0], xi)
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-9)


def test_avoidance_proximity_switches_objectives_off():
    xi = np.array([0.0, 0.0])
    robots = {"peer": np.array([0.7, 0.0])}  # inside R = 1 (avoidance on), within R_hat (no proximity)
    off = ControllerParams(robot_pair=PairParams(AvoidanceParams(enabled=False), ProximityParams()))
    assert avoidance_proximity(xi, robots, {}, off)[0] == 0.0
    on = ControllerParams()
    v, g = avoidance_proximity(xi, robots, {}, on)
    expected = on.robot_pair.avoidance.gamma * avoidance_objective(xi - robots["peer"], 1.0, 0.5)[0]
    assert v == pytest.approx(expected)
    assert g[0] > 0  # pushed away: descent -g points to -x


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: avoidance_objective(np.zeros((2, 3)), 1.0, 0.5), r"shape \(m, 2\)"),
        (lambda: avoidance_objective([1.0, 0.0], 0.5, 0.5), "r < R"),
        (lambda: avoidance_gradient([1.0, 0.0], 1.0, 0.5, 1.5), r"k must be in \(0, 1\)"),
        (lambda: proximity_objective([1.0, 0.0], -1.0), "R_hat must be finite and > 0"),
        (lambda: delta_norm([1.0], [[1.0, 0.0]], [1.0], 0.5), "delta must be finite and >= 1"),
        (lambda: delta_norm([1.0, 2.0], [[1.0, 0.0]], [1.0]), r"gradients must have shape \(2, 2\)"),
        (lambda: AvoidanceParams(detection_radius_m=0.4, safety_radius_m=0.5),
         "safety_radius_m must be < detection_radius_m"),
        (lambda: AvoidanceParams(inner_factor=0.0), r"inner_factor must be in \(0, 1\)"),
        (lambda: ProximityParams(radius_m=float("nan")), "radius_m must be a finite number > 0"),
        (lambda: ControllerParams(delta=0.5), "delta must be a finite number >= 1"),
        (lambda: ControllerParams(robot_pairs={1: "x"}), r"robot_pairs\[1\] must be a PairParams"),
        (lambda: avoidance_proximity([0.0], {}, {}, ControllerParams()), "position_m must be a finite"),
    ],
)
def test_bad_arguments(call, message):
    with pytest.raises(ValueError, match=message):
        call()
