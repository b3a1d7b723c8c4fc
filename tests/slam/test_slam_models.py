"""Process model (S 18) and range–bearing sensor (S 20): hand values, Jacobians, inverse model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from testbed.slam import MotionModel, RangeBearingSensor, SlamArgumentError, wrap_angle
from testbed.slam.models import motion_jacobians

MOTION = MotionModel(dt_s=0.5, sigma_speed_mps=0.1, sigma_turn_rate_radps=0.05)
SENSOR = RangeBearingSensor(sigma_range_m=0.4, sigma_bearing_rad=0.02)


def numeric_jacobian(f, x, eps=1e-6):
    x = np.asarray(x, dtype=float)
    cols = []
    for e in np.eye(x.size):
        d = (np.asarray(f(x + eps * e)) - np.asarray(f(x - eps * e))) / (2 * eps)
        cols.append(d.reshape(-1))
    return np.column_stack(cols)


def test_step_rotates_then_translates_by_hand():
    # φ' = 0.2 + 0.4·0.5 = 0.4; travel 2·0.5 = 1 m along 0.4 rad.
    pose = MOTION.step([1.0, 2.0, 0.2], 2.0, 0.4)
    np.testing.assert_allclose(pose, [1.0 + math.cos(0.4), 2.0 + math.sin(0.4), 0.4], atol=1e-15)
    # Noise enters as actuator noise on v and γ (S 18).
    noisy = MOTION.step([1.0, 2.0, 0.2], 2.0, 0.4, noise=[0.2, -0.4])
    np.testing.assert_allclose(noisy, [1.0 + 1.1 * math.cos(0.2), 2.0 + 1.1 * math.sin(0.2), 0.2], atol=1e-15)


def test_step_wraps_the_heading():
    pose = MOTION.step([0.0, 0.0, math.pi - 0.05], 1.0, 0.4)
    assert pose[2] == pytest.approx(-math.pi + 0.15)


def test_motion_jacobians_match_finite_differences():
    pose, v, g = np.array([0.3, -1.0, 2.9]), 1.3, -0.7
    F, G = MOTION.jacobians(pose, v, g)
    np.testing.assert_allclose(F, numeric_jacobian(lambda p: MOTION.step(p, v, g), pose), atol=1e-8)
    np.testing.assert_allclose(G, numeric_jacobian(lambda n: MOTION.step(pose, v, g, n), [0.0, 0.0]), atol=1e-8)
    # The batched form used by the planner agrees.
    Fb, Gb = motion_jacobians(pose[2], v, np.array([g, 0.1]), MOTION.dt_s)
    np.testing.assert_allclose(Fb[0], F)
    np.testing.assert_allclose(Gb[0], G)
    assert np.linalg.det(F) == pytest.approx(1.0)


def test_measure_by_hand_and_bearing_relative_to_heading():
    z = SENSOR.measure([1.0, 1.0, math.pi / 2], [[4.0, 5.0], [1.0, -1.0]])
    np.testing.assert_allclose(z[0], [5.0, math.atan2(4.0, 3.0) - math.pi / 2])
    # Straight behind: bearing ±π, wrapped to the project's (−π, π].
    np.testing.assert_allclose(z[1], [2.0, math.pi])


def test_sensor_jacobians_match_finite_differences():
    pose = np.array([0.5, -0.2, 2.0])
    beacons = np.array([[3.0, 1.0], [-2.0, -4.0]])
    hp, hb = SENSOR.jacobians(pose, beacons)
    for i, b in enumerate(beacons):
        num_p = numeric_jacobian(lambda p: SENSOR.measure(p, b[None])[0], pose)
        num_b = numeric_jacobian(lambda q: SENSOR.measure(pose, q[None])[0], b)
        np.testing.assert_allclose(hp[i], num_p, atol=1e-8)
        np.testing.assert_allclose(hb[i], num_b, atol=1e-8)


def test_inverse_model_round_trip_and_jacobians():
    pose = np.array([1.0, 2.0, -2.5])
    z = np.array([3.5, 2.8])
    b = SENSOR.inverse(pose, z)
    back = SENSOR.measure(pose, b[None])[0]
    assert back[0] == pytest.approx(z[0])
    assert wrap_angle(back[1] - z[1]) == pytest.approx(0.0, abs=1e-12)
    gp, gz = SENSOR.inverse_jacobians(pose, z)
    np.testing.assert_allclose(gp, numeric_jacobian(lambda p: SENSOR.inverse(p, z), pose), atol=1e-8)
    np.testing.assert_allclose(gz, numeric_jacobian(lambda q: SENSOR.inverse(pose, q), z), atol=1e-8)
    assert np.linalg.det(gz) == pytest.approx(z[0])


def test_visibility_range_limit_and_field_of_view():
    sensor = RangeBearingSensor(0.4, 0.02, max_range_m=5.0, fov_rad=math.pi / 2, min_range_m=0.5)
    pose = [0.0, 0.0, 0.0]
    beacons = [[3.0, 0.5], [6.0, 0.0], [1.0, 2.0], [-3.0, 0.0], [0.2, 0.0]]
    np.testing.assert_array_equal(sensor.visible(pose, beacons), [True, False, False, False, False])
    assert not sensor.all_around and SENSOR.all_around
    np.testing.assert_array_equal(SENSOR.visible(pose, beacons), [True] * 5)


def test_simulate_draws_the_same_amount_and_marks_unseen():
    sensor = RangeBearingSensor(0.4, 0.02, max_range_m=4.0)
    beacons = np.array([[3.0, 0.0], [10.0, 0.0]])
    z, seen = sensor.simulate([0, 0, 0], beacons, np.random.default_rng(1))
    np.testing.assert_array_equal(seen, [True, False])
    assert np.isnan(z[1]).all() and np.isfinite(z[0]).all()
    z2, _ = SENSOR.simulate([0, 0, 0], beacons, np.random.default_rng(1))
    np.testing.assert_array_equal(z[0], z2[0])  # same stream, same draw, whatever is visible


def test_noise_statistics_match_sigmas():
    rng = np.random.default_rng(7)
    pose, b = np.array([0.0, 0.0, 0.0]), np.array([[4.0, 3.0]])
    zs = np.array([SENSOR.simulate(pose, b, rng)[0][0] for _ in range(2000)])
    assert np.std(zs[:, 0]) == pytest.approx(0.4, rel=0.05)
    assert np.std(zs[:, 1]) == pytest.approx(0.02, rel=0.05)


def test_argument_errors_name_component_value_and_expectation():
    with pytest.raises(SlamArgumentError, match="MotionModel: dt_s must be a finite number > 0, got 0.0"):
        MotionModel(0.0, 0.1, 0.1)
    with pytest.raises(SlamArgumentError, match="sigma_speed_mps must be a finite number >= 0"):
        MotionModel(1.0, -0.1, 0.1)
    with pytest.raises(SlamArgumentError, match=r"fov_rad must be in \(0, 2π\]"):
        RangeBearingSensor(0.1, 0.1, fov_rad=7.0)
    with pytest.raises(SlamArgumentError, match="min_range_m=2.0 must be below max_range_m=1.0"):
        RangeBearingSensor(0.1, 0.1, max_range_m=1.0, min_range_m=2.0)
    with pytest.raises(SlamArgumentError, match=r"pose must have shape \(3,\)"):
        SENSOR.measure([0.0, 0.0], [[1.0, 1.0]])
    with pytest.raises(SlamArgumentError, match="a beacon sits on the robot"):
        SENSOR.jacobians([1.0, 1.0, 0.0], [[1.0, 1.0]])
    with pytest.raises(SlamArgumentError, match="rng must be a numpy.random.Generator"):
        SENSOR.simulate([0, 0, 0], [[1.0, 1.0]], 3)
