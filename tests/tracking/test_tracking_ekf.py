"""Target EKF and measurement models: hand-computed values, Jacobians, consistency."""

from __future__ import annotations

import numpy as np
import pytest

from testbed.tracking import Observation, SensorModel, TargetEKF, constant_velocity_model
from testbed.tracking.models import measure, measurement_jacobian, simulate_measurement, wrap_angle
from testbed.tracking.objective import posterior_information

MODELS = {
    "distance+bearing": SensorModel.distance_bearing(0.5, 0.1),
    "bearing": SensorModel.bearing_only(0.1),
    "distance": SensorModel.distance_only(0.5),
}


def test_constant_velocity_model_by_hand():
    phi, qd = constant_velocity_model(0.5, 2.0)
    np.testing.assert_allclose(phi[0], [1, 0, 0.5, 0])
    np.testing.assert_allclose(phi[3], [0, 0, 0, 1])
    # q δt³/3 = 2·0.125/3, q δt²/2 = 0.25, q δt = 1.
    np.testing.assert_allclose(np.diag(qd), [1 / 12, 1 / 12, 1.0, 1.0])
    assert qd[0, 2] == pytest.approx(0.25) and qd[0, 1] == 0.0


@pytest.mark.parametrize("name", sorted(MODELS), ids=sorted(MODELS))
def test_jacobian_matches_finite_differences(name):
    sensor = MODELS[name]
    pose = np.array([1.0, -2.0, 0.3])
    x = np.array([4.0, 2.5, 1.0, -1.0])
    H = measurement_jacobian(sensor, pose, x)
    assert H.shape == (sensor.dim, 4)
    eps = 1e-6
    num = np.column_stack(
        [(measure(sensor, pose, x + eps * e) - measure(sensor, pose, x - eps * e)) / (2 * eps) for e in np.eye(4)]
    )
    np.testing.assert_allclose(H, num, atol=1e-8)


def test_bearing_is_relative_to_heading_and_wrapped():
    z = measure(SensorModel.bearing_only(0.1), [0.0, 0.0, np.pi / 2], [-1.0, -0.001])
    # atan2 ≈ −π + 0.001, minus π/2 → wraps to +π/2 + 0.001.
    assert z[0] == pytest.approx(np.pi / 2 + 0.001, abs=1e-6)
    assert wrap_angle(np.pi) == pytest.approx(np.pi)
    assert wrap_angle(-np.pi) == pytest.approx(np.pi)
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)


def test_distance_update_by_hand():
    # Sensor at the origin, estimate at (3, 4): u = (0.6, 0.8), H P Hᵀ = 4, S = 4 + σ² = 5.
    ekf = TargetEKF([3.0, 4.0, 0.0, 0.0], np.diag([4.0, 4.0, 1.0, 1.0]), 0.1, 1.0)
    ekf.update([Observation(SensorModel.distance_only(1.0), [0, 0, 0], [5.5])])
    u = np.array([0.6, 0.8])
    expected_pp = 4.0 * np.eye(2) - 16.0 * np.outer(u, u) / 5.0
    np.testing.assert_allclose(ekf.position_cov, expected_pp, atol=1e-12)
    # Mean moves along u by K·y = (4/5)·0.5.
    np.testing.assert_allclose(ekf.position, [3.0, 4.0] + 0.4 * u, atol=1e-12)
    np.testing.assert_allclose(ekf.P[2:, 2:], np.eye(2), atol=1e-12)


def test_predict_by_hand():
    ekf = TargetEKF([0.0, 0.0, 1.0, 2.0], np.eye(4), 0.5, 2.0)
    ekf.predict()
    np.testing.assert_allclose(ekf.x, [0.5, 1.0, 1.0, 2.0])
    # Φ I Φᵀ: position 1 + δt² = 1.25, plus q δt³/3 = 1/12.
    assert ekf.P[0, 0] == pytest.approx(1.25 + 1 / 12)
    assert ekf.P[0, 2] == pytest.approx(0.5 + 0.25)


def test_posterior_position_covariance_is_lemma_1():
    # (Z 20): the EKF's posterior position block equals the inverse of (Z 22)'s information.
    P = np.array([[3.0, 0.4, 0.5, 0.1], [0.4, 2.0, 0.0, 0.3], [0.5, 0.0, 4.0, 0.2], [0.1, 0.3, 0.2, 5.0]])
    x = np.array([1.0, 2.0, 0.5, -0.5])
    sensors = [MODELS["distance+bearing"], MODELS["bearing"], MODELS["distance"]]
    poses = np.array([[5.0, 2.0, 0.0], [1.0, -3.0, 1.0], [-2.0, 4.0, -2.0]])
    ekf = TargetEKF(x, P, 0.1, 1.0)
    obs = [Observation(s, p, measure(s, p, x)) for s, p in zip(sensors, poses)]
    ekf.update(obs)
    w = np.array([s.info_weights for s in sensors])
    info = posterior_information(P[:2, :2], poses[:, :2] - x[:2], w)
    np.testing.assert_allclose(ekf.position_cov, np.linalg.inv(info), rtol=1e-10)


def test_bearing_innovation_is_wrapped_across_pi():
    ekf = TargetEKF([-5.0, 0.01, 0.0, 0.0], np.diag([1.0, 1.0, 1.0, 1.0]), 0.1, 1.0)
    sensor = SensorModel.bearing_only(0.05)
    # Predicted bearing ≈ π − 0.002; measured −π + 0.002 is 0.004 rad away, not 2π.
    ekf.update([Observation(sensor, [0, 0, 0], [-np.pi + 0.002])])
    assert abs(ekf.position[1] - 0.01) < 0.05


def test_empty_update_changes_nothing():
    ekf = TargetEKF([1.0, 2.0, 0.0, 0.0], np.eye(4), 0.1, 1.0)
    ekf.update([])
    np.testing.assert_array_equal(ekf.x, [1.0, 2.0, 0.0, 0.0])


def test_filter_is_consistent_on_a_simple_case():
    # Static sensors around a target moving with the model: NEES averages to the dimension.
    rng = np.random.default_rng(11)
    dt, q = 0.1, 0.5
    phi, qd = constant_velocity_model(dt, q)
    L = np.linalg.cholesky(qd)
    sensor = SensorModel.distance_bearing(0.3, 0.05)
    poses = np.array([[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [-8.0, -8.0, 0.0]])
    nees = []
    for run in range(20):
        P0 = np.diag([1.0, 1.0, 0.5, 0.5])
        x = np.array([0.0, 0.0, 1.0, -0.5])
        ekf = TargetEKF(x + np.linalg.cholesky(P0) @ rng.standard_normal(4), P0, dt, q)
        for _ in range(40):
            x = phi @ x + L @ rng.standard_normal(4)
            ekf.predict()
            ekf.update([Observation(sensor, p, simulate_measurement(sensor, p, x[:2], rng)) for p in poses])
            e = x - ekf.x
            nees.append(e @ np.linalg.solve(ekf.P, e))
    mean = float(np.mean(nees))
    # 800 samples of a χ²₄ (correlated in time): mean within ±15 % of 4.
    assert 3.4 < mean < 4.6
