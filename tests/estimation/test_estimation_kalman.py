"""The thesis Kalman filter against hand-computed values."""

import math

import numpy as np
import pytest

from testbed.estimation.kalman import THESIS_Q, THESIS_R, KalmanConfig, ThesisKalman


def test_thesis_matrices():
    np.testing.assert_allclose(THESIS_Q, [[1e-4, 0, 1e-5], [0, 1e-4, 1e-5], [1e-5, 1e-5, 1e-4]])
    np.testing.assert_allclose(THESIS_R, [[1, 0, 0.1], [0, 1, 0.1], [0.1, 0.1, 1]])
    kf = ThesisKalman()
    np.testing.assert_allclose(kf.covariance, np.eye(3))


def test_predict_by_hand():
    kf = ThesisKalman()
    kf.reset(np.array([1.0, 2.0, math.pi / 3]))
    v, w, dt = 0.4, -0.5, 0.001
    kf.predict(v, w, dt)
    th = math.pi / 3
    expected = [1.0 + math.cos(th) * dt * v, 2.0 + math.sin(th) * dt * v, th + dt * w]
    np.testing.assert_allclose(kf.state, expected, rtol=0, atol=1e-15)
    # At the thesis's 1 ms step, P <- P + Q exactly.
    np.testing.assert_allclose(kf.covariance, np.eye(3) + THESIS_Q, atol=1e-15)


def test_q_scales_with_step():
    kf = ThesisKalman()
    kf.predict(0.0, 0.0, 0.01)
    np.testing.assert_allclose(kf.covariance, np.eye(3) + 10 * THESIS_Q, atol=1e-14)


def test_b_uses_heading_before_the_step():
    kf = ThesisKalman()
    kf.reset(np.array([0.0, 0.0, 0.0]))
    kf.predict(1.0, math.pi / 2, 1.0)  # B at θ = 0: all of v goes along x
    np.testing.assert_allclose(kf.state, [1.0, 0.0, math.pi / 2], atol=1e-12)


def test_update_gain_on_known_p():
    p = np.array([[0.5, 0.1, 0.0], [0.1, 0.4, 0.05], [0.0, 0.05, 0.3]])
    kf = ThesisKalman(KalmanConfig(p0=tuple(map(tuple, p))))
    x0 = np.array([1.0, 1.0, 0.2])
    kf.reset(x0)
    z = np.array([1.3, 0.8, 0.25])
    kf.update(z)
    r = THESIS_R
    k = p @ np.linalg.inv(p + r)
    np.testing.assert_allclose(kf.gain, k, atol=1e-12)
    np.testing.assert_allclose(kf.state, x0 + k @ (z - x0), atol=1e-12)
    np.testing.assert_allclose(kf.covariance, (np.eye(3) - k) @ p, atol=1e-12)


def test_scalar_closed_form_with_identity_p():
    # P = I, R = I (diagonal): K = 1/2 I, so the update goes half-way and halves P.
    eye = tuple(map(tuple, np.eye(3)))
    kf = ThesisKalman(KalmanConfig(r=eye, p0=eye))
    kf.update(np.array([2.0, -2.0, 1.0]))
    np.testing.assert_allclose(kf.state, [1.0, -1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(kf.covariance, 0.5 * np.eye(3), atol=1e-12)


def test_steady_gain_trusts_dead_reckoning():
    # 1 kHz prediction, 100 Hz mocap: the steady gain is small (Q << R), as in the thesis.
    kf = ThesisKalman()
    for _ in range(2000):
        for _ in range(10):
            kf.predict(0.0, 0.0, 0.001)
        kf.update(np.zeros(3))
    assert 0.01 < kf.gain[0, 0] < 0.2


def test_bad_inputs():
    with pytest.raises(ValueError, match="symmetric"):
        KalmanConfig(q=((1, 0.5, 0), (0, 1, 0), (0, 0, 1)))
    with pytest.raises(ValueError, match="3x3"):
        KalmanConfig(r=((1, 0), (0, 1)))
    with pytest.raises(ValueError, match="dt_s"):
        ThesisKalman().predict(0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match="finite"):
        ThesisKalman().update(np.array([0.0, np.nan, 0.0]))


def test_equal_step_by_step_to_filterpys_kalman_filter():
    """The filter is written out (filterpy's import costs every agent about a second); it must
    stay the same filter as filterpy's KalmanFilter with F = H = I and B u as the thesis's."""
    from filterpy.kalman import KalmanFilter

    from testbed.estimation.kalman import KalmanConfig, ThesisKalman
    cfg = KalmanConfig(q=tuple(map(tuple, 1e-3 * np.array([[1, 0, 0.1], [0, 1, 0.1], [0.1, 0.1, 1]]))),
                       r=tuple(map(tuple, 0.05 * np.array([[1, 0, 0.1], [0, 1, 0.1], [0.1, 0.1, 1]]))))
    ours = ThesisKalman(cfg)
    ref = KalmanFilter(dim_x=3, dim_z=3, dim_u=2)
    ref.F, ref.H, ref.R, ref.P = np.eye(3), np.eye(3), np.array(cfg.r), np.array(cfg.p0)
    ref.x = np.zeros((3, 1))
    rng = np.random.default_rng(4)
    for k in range(400):
        v, w, dt = rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(0.001, 0.02)
        B = ours.control_matrix(dt)
        ours.predict(v, w, dt)
        ref.predict(u=np.array([[v], [w]]), B=B, Q=np.array(cfg.q) * dt / cfg.q_reference_dt_s)
        if k % 7 == 0:
            z = ours.state + rng.normal(0, 0.2, 3)
            ours.update(z)
            ref.update(z.reshape(3, 1))
            np.testing.assert_allclose(ours.gain, ref.K, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(ours.state, ref.x[:, 0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(ours.covariance, ref.P, rtol=1e-12, atol=1e-15)
