"""The fusion centre (EKF + planner per period), without sockets: fed simulated measurements of a
target on a known path, it converges, stays consistent, and its goals obey the step limit and rho."""

import numpy as np
import pytest

from testbed.tracking import SensorModel
from testbed.tracking.fusion_centre import FusionCentre, SensorSpec
from testbed.tracking.metrics import TrackingMetrics
from testbed.tracking.models import simulate_measurement

DT = 0.5


def _run(steps=60, seed=3, drop=()):
    rng = np.random.default_rng(seed)
    model = SensorModel.distance_bearing(0.05, 0.05)
    specs = {1: SensorSpec(model, 1.0, 0.12), 2: SensorSpec(model, 1.0, 0.12)}
    fc = FusionCentre(specs, [1.0, 1.0, 0.0, 0.0], np.diag([0.1, 0.1, 0.01, 0.01]), DT, 1e-3)
    poses = {1: np.array([1.2, 2.69, 0.0]), 2: np.array([3.34, 1.17, 2.0])}
    metrics = TrackingMetrics()
    worst_step, worst_rho, feasible = 0.0, np.inf, 0
    for k in range(steps):
        t = k * DT
        target = np.array([1.23, 1.16]) + t * np.array([0.098, 0.02])
        z = {i: None if (k, i) in drop else simulate_measurement(model, poses[i], target, rng) for i in poses}
        step = fc.step(t, z, poses)
        metrics.add(t, step.x[:2], step.P[:2, :2], target)
        predicted = fc.ekf.position
        for i, g in step.goals.items():
            c = poses[i][:2] - predicted
            r = min(0.12 * DT, float(np.hypot(*c)))
            worst_step = max(worst_step, float(np.hypot(*(g - poses[i][:2]))))
            if np.hypot(*c) + r >= 1.0:  # a feasible point exists: the goal keeps rho
                worst_rho = min(worst_rho, float(np.hypot(*(g - predicted))))
                feasible += 1
            else:  # none (case IV): straight away from the prediction by r
                np.testing.assert_allclose(g, poses[i][:2] + r * c / np.hypot(*c), atol=1e-9)
            heading = np.arctan2(*(g - poses[i][:2])[::-1])
            poses[i] = np.array([g[0], g[1], heading])  # the robots reach their goals
    assert feasible > steps  # most goals had a feasible point: the rho check below is not vacuous
    return metrics.summary(), worst_step, worst_rho


def test_converges_and_is_consistent():
    s, worst_step, worst_rho = _run()
    assert s["initial_error_m"] < np.hypot(0.23, 0.16)  # the first measurements already helped
    assert s["rms_error_second_half_m"] < 0.05
    assert s["max_error_second_half_m"] < 0.1
    assert 0.5 < s["mean_nees"] < 4.0
    assert s["inside_3sigma_fraction"] >= 0.9
    assert worst_step <= 0.12 * DT + 1e-9
    assert worst_rho >= 1.0 - 1e-6


def test_undetected_sensor_is_not_fused_but_still_planned():
    model = SensorModel.distance_only(0.05)
    fc = FusionCentre({0: SensorSpec(model, 0.5, 0.2)}, [0, 0, 0, 0], np.eye(4), DT, 1e-3)
    before = fc.ekf.P.copy()
    step = fc.step(0.0, {0: None}, {0: np.array([3.0, 0.0, 0.0])})
    assert step.n_observations == 0
    np.testing.assert_allclose(step.P, before)  # nothing fused
    # kappa = 0: it closes in on the prediction by its step, r = v_max dt.
    np.testing.assert_allclose(step.goals[0], [2.9, 0.0], atol=1e-9)


def test_sensor_without_a_pose_is_skipped():
    model = SensorModel.bearing_only(0.05)
    fc = FusionCentre({0: SensorSpec(model, 0.5, 0.2), 1: SensorSpec(model, 0.5, 0.2)}, [0, 0, 0, 0], np.eye(4), DT, 1e-3)
    step = fc.step(0.0, {0: np.array([np.pi]), 1: np.array([0.0])}, {0: np.array([3.0, 0.0, 0.0])})
    assert step.n_observations == 1 and set(step.goals) == {0}


def test_the_keepout_grows_by_the_predictions_sigma_and_the_robots_lag():
    model = SensorModel.distance_bearing(0.05, 0.05)
    P0 = np.diag([0.09, 0.04, 0.01, 0.01])
    plain = FusionCentre({0: SensorSpec(model, 1.0, 0.12)}, [0, 0, 0, 0], P0, DT, 1e-3)
    wide = FusionCentre({0: SensorSpec(model, 1.0, 0.12, margin_sigmas=3.0, margin_lag=True)}, [0, 0, 0, 0], P0, DT, 1e-3)
    pose = np.array([2.0, 0.0, 0.0])
    a = plain.step(0.0, {0: None}, {0: pose})
    b = wide.step(0.0, {0: None}, {0: pose})
    assert a.keepout_m == {0: 1.0}
    # No goal yet, so no lag: rho + 3 sigma of the prediction's wider axis (x: 0.09 m^2 + q's growth).
    sigma = np.sqrt(np.linalg.eigvalsh(wide.ekf.position_cov)[-1])
    assert sigma > 0.3
    assert b.keepout_m[0] == pytest.approx(1.0 + 3 * sigma)
    # The robot got only half way to its goal: the next keep-out adds what it lags by.
    g = b.goals[0]
    halfway = (pose[:2] + g) / 2
    c = wide.step(DT, {0: None}, {0: np.array([*halfway, 0.0])})
    sigma = np.sqrt(np.linalg.eigvalsh(wide.ekf.position_cov)[-1])
    assert c.keepout_m[0] == pytest.approx(1.0 + 3 * sigma + np.hypot(*(g - halfway)))
    # The goal honours it: at the enlarged radius from the prediction, or as far out as one step goes.
    d = np.hypot(*(c.goals[0] - wide.ekf.position))
    assert d >= c.keepout_m[0] - 1e-9 or np.hypot(*(c.goals[0] - halfway)) == pytest.approx(0.12 * DT)


def test_a_hundred_sensors_fuse_to_the_batch_posterior():
    # The O(M) information-form update against the stacked 2M x 2M one it replaced, through the
    # fusion centre's own step: heterogeneous sensors all round the target.
    import landed_reference as landed
    from testbed.tracking import Observation

    rng = np.random.default_rng(8)
    kinds = (SensorModel.distance_bearing(0.05, 0.05), SensorModel.bearing_only(0.05), SensorModel.distance_only(0.05))
    specs = {i: SensorSpec(kinds[i % 3], 1.0, 0.12) for i in range(100)}
    x0, P0 = np.array([1.0, 1.0, 0.1, 0.0]), np.diag([0.1, 0.1, 0.01, 0.01])
    fc = FusionCentre(specs, x0, P0, DT, 1e-3)
    target = np.array([1.2, 0.9])
    poses = {i: np.array([*(target + rng.uniform(1.0, 3.0) * np.array([np.cos(a), np.sin(a)])), rng.uniform(-np.pi, np.pi)])
             for i, a in enumerate(rng.uniform(-np.pi, np.pi, 100))}
    z = {i: simulate_measurement(specs[i].model, poses[i], target, rng) for i in poses}
    step = fc.step(0.0, z, poses)
    assert step.n_observations == 100 and len(step.goals) == 100
    x_ref, P_ref = landed.ekf_batch_update(x0, P0, [Observation(specs[i].model, poses[i], z[i]) for i in sorted(z)])
    np.testing.assert_allclose(step.P, P_ref, rtol=1e-9, atol=1e-9 * np.abs(P_ref).max())
    np.testing.assert_allclose(step.x, x_ref, rtol=1e-9, atol=1e-9)
