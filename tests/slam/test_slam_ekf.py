"""EKF-SLAM (S 5)–(S 9): prediction, beacon initialisation, update, covariance health, consistency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2
from slam_helpers import MOTION, SENSOR, mapped_estimate

from testbed.slam import (
    BeaconObservation,
    CirclePlanner,
    RangeBearingSensor,
    SlamArgumentError,
    SlamEKF,
    SlamEstimate,
    add_beacon,
    predict,
    update,
)
from testbed.slam.ekf import observations_from_array
from testbed.slam.simulation import nees, paper_setup, run_episode


def test_predict_moves_only_the_robot_rows():
    est, _, _ = mapped_estimate(np.random.default_rng(1))
    out = predict(est, MOTION, 0.5, 0.2)
    np.testing.assert_allclose(out.mean[:3], MOTION.step(est.pose, 0.5, 0.2))
    np.testing.assert_array_equal(out.mean[3:], est.mean[3:])
    np.testing.assert_array_equal(out.cov[3:, 3:], est.cov[3:, 3:])
    F, G = MOTION.jacobians(est.pose, 0.5, 0.2)
    np.testing.assert_allclose(out.cov[:3, :3], F @ est.cov[:3, :3] @ F.T + G @ MOTION.noise_cov @ G.T)
    np.testing.assert_allclose(out.cov[:3, 3:], F @ est.cov[:3, 3:])


def test_beacon_initialisation_by_hand():
    # Robot at the origin heading +y, beacon seen 4 m dead ahead: b = (0, 4).
    P_rr = np.diag([0.01, 0.02, 0.001])
    est = SlamEstimate.initial([0.0, 0.0, math.pi / 2], P_rr)
    out = add_beacon(est, SENSOR, BeaconObservation(7, 4.0, 0.0))
    assert out.beacon_ids == (7,)
    np.testing.assert_allclose(out.beacons_xy, [[0.0, 4.0]], atol=1e-15)
    # G_p = [[1, 0, −r sin a], [0, 1, r cos a]] with a = π/2: [[1, 0, −4], [0, 1, 0]].
    gp = np.array([[1.0, 0.0, -4.0], [0.0, 1.0, 0.0]])
    # G_z R G_zᵀ: bearing noise sideways (x) with r² σ_θ², range noise along y.
    sr, sb = SENSOR.sigma_range_m, SENSOR.sigma_bearing_rad
    expected_bb = gp @ P_rr @ gp.T + np.diag([16.0 * sb**2, sr**2])
    np.testing.assert_allclose(out.beacon_cov(7), expected_bb, atol=1e-15)
    np.testing.assert_allclose(out.cov[3:, :3], gp @ P_rr, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(out.cov) > 0.0)


def test_beacon_initialisation_matches_monte_carlo_of_the_inverse_model():
    # For small noise, the linearised initial covariance is the spread of b = g(pose, z).
    rng = np.random.default_rng(3)
    P_rr = np.diag([1e-4, 2e-4, 1e-5])
    sensor = RangeBearingSensor(0.05, 0.005)
    pose, z = np.array([1.0, -2.0, 0.3]), np.array([3.0, -0.7])
    out = add_beacon(SlamEstimate.initial(pose, P_rr), sensor, BeaconObservation(0, *z))
    poses = pose + rng.standard_normal((20000, 3)) @ np.linalg.cholesky(P_rr).T
    zs = z + rng.standard_normal((20000, 2)) * [0.05, 0.005]
    samples = np.array([sensor.inverse(p, q) for p, q in zip(poses, zs)])
    np.testing.assert_allclose(np.cov(samples.T), out.beacon_cov(0), rtol=0.05)
    cross = (samples - samples.mean(0)).T @ (poses - poses.mean(0)) / (len(samples) - 1)
    # Five standard errors of a sample cross-covariance, σ_b σ_p / √n, element by element.
    se = np.sqrt(np.outer(samples.var(0), poses.var(0)) / len(samples))
    assert np.all(np.abs(cross - out.cov[3:, :3]) < 5.0 * se)


def test_first_observation_initialises_and_is_not_reused():
    est = SlamEstimate.initial([0.0, 0.0, 0.0], np.diag([1e-3, 1e-3, 1e-4]))
    out = update(est, SENSOR, [BeaconObservation(2, 3.0, 0.5), BeaconObservation(5, 2.0, -1.0)])
    assert out.beacon_ids == (2, 5)
    # No update happened: the pose block is the prior's.
    np.testing.assert_array_equal(out.cov[:3, :3], est.cov)
    # The two new beacons are correlated through the pose.
    cross = out.cov[3:5, 5:7]
    gp2, _ = SENSOR.inverse_jacobians(est.pose, [3.0, 0.5])
    gp5, _ = SENSOR.inverse_jacobians(est.pose, [2.0, -1.0])
    np.testing.assert_allclose(cross, gp2 @ est.cov @ gp5.T, atol=1e-15)


def test_update_pulls_towards_the_measurement_and_shrinks_covariance():
    est, truth, beacons = mapped_estimate(np.random.default_rng(4))
    z = SENSOR.measure(truth, beacons)
    out = update(est, SENSOR, observations_from_array(z, np.ones(3, bool), range(3)))
    err_before = np.linalg.norm(est.beacons_xy - beacons)
    err_after = np.linalg.norm(out.beacons_xy - beacons)
    assert err_after < err_before
    # The update can only remove uncertainty: P⁺ ⪯ P.
    assert np.linalg.eigvalsh(est.cov - out.cov).min() > -1e-12
    assert np.trace(out.cov) < np.trace(est.cov)


def test_bearing_innovation_is_wrapped_across_pi():
    est = SlamEstimate.initial([0.0, 0.0, 0.0], np.diag([1e-4, 1e-4, 1e-5]))
    est = add_beacon(est, SENSOR, BeaconObservation(0, 3.0, math.pi - 0.001))
    # A measured bearing of −π + 0.001 is 0.002 rad away, not 2π.
    out = update(est, SENSOR, [BeaconObservation(0, 3.0, -math.pi + 0.001)])
    assert np.linalg.norm(out.beacons_xy[0] - est.beacons_xy[0]) < 0.01
    assert abs(out.pose[2]) < 0.01


def test_covariance_stays_symmetric_positive_definite_over_a_long_run():
    rng = np.random.default_rng(5)
    est, truth, beacons = mapped_estimate(rng, n_beacons=4, steps=150)
    assert np.array_equal(est.cov, est.cov.T)
    eig = np.linalg.eigvalsh(est.cov)
    assert eig.min() > 0.0
    # …and the arrays of an estimate cannot be changed behind its back.
    with pytest.raises(ValueError):
        est.cov[0, 0] = 1.0


def test_ekf_holder_runs_predict_and_update():
    rng = np.random.default_rng(6)
    beacons = np.array([[2.0, 1.0], [-1.0, 3.0]])
    ekf = SlamEKF(MOTION, SENSOR, [0.0, 0.0, 0.0], np.diag([1e-4, 1e-4, 1e-5]))
    truth = np.zeros(3)
    for _ in range(5):
        z, seen = SENSOR.simulate(truth, beacons, rng)
        ekf.update(observations_from_array(z, seen, [10, 11]))
        ekf.predict(0.5, 0.1)
        truth = MOTION.step(truth, 0.5, 0.1)
    assert ekf.estimate.beacon_ids == (10, 11)
    assert np.linalg.norm(ekf.estimate.beacons_xy - beacons) < 1.0


def test_nees_is_inside_its_95_percent_band_over_monte_carlo_runs():
    # The whole-state NEES averaged over R runs, step by step, against χ²_{R·M}/R.
    setup = paper_setup(3, 25)
    runs = 30
    planner = CirclePlanner(setup.circle_turn_rate_radps)
    values = np.array([run_episode(setup, planner, seed=11, run=r).nees for r in range(runs)])
    m = 3 + 2 * 3
    lo, hi = chi2.ppf([0.025, 0.975], runs * m) / runs
    mean = values.mean(axis=0)
    inside = (mean >= lo) & (mean <= hi)
    # 95 % of steps expected inside; steps are correlated, so ask for 80 % and no wild outlier.
    assert inside.mean() >= 0.8, (mean.round(2), lo, hi)
    assert mean.max() < 1.5 * hi
    assert lo < values.mean() < hi


def test_update_argument_errors():
    est = SlamEstimate.initial([0.0, 0.0, 0.0], np.eye(3) * 1e-3)
    with pytest.raises(SlamArgumentError, match=r"each beacon may be observed once per step, got ids \[1, 1\]"):
        update(est, SENSOR, [BeaconObservation(1, 2.0, 0.0), BeaconObservation(1, 2.0, 0.1)])
    with pytest.raises(SlamArgumentError, match="needs a range > 0 to be initialised, got -1.0"):
        update(est, SENSOR, [BeaconObservation(1, -1.0, 0.0)])
    with pytest.raises(SlamArgumentError, match="observations\\[0\\] must be a BeaconObservation"):
        update(est, SENSOR, [(1, 2.0, 0.0)])
    with pytest.raises(SlamArgumentError, match="pose_cov must be positive definite"):
        SlamEstimate.initial([0.0, 0.0, 0.0], np.zeros((3, 3)))
    with pytest.raises(SlamArgumentError, match=r"with 1 beacons mean must have shape \(5,\)"):
        SlamEstimate(np.zeros(3), np.eye(3), (4,))
    with pytest.raises(SlamArgumentError, match="beacon 9 is not mapped"):
        est.beacon_cov(9)


def test_nees_helper_by_hand():
    est = SlamEstimate.initial([0.0, 0.0, 0.0], np.diag([4.0, 1.0, 0.25]))
    assert nees(est, [2.0, 1.0, 0.5], np.zeros((0, 2))) == pytest.approx(1.0 + 1.0 + 1.0)
