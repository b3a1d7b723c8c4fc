"""The compiled solver, GSR sweep and baselines, and the information-form EKF update, against the
code they replaced (landed_reference.py, the tree before issue 33) on random instances."""

from __future__ import annotations

import numpy as np
import pytest

import landed_reference as landed
from tracking_helpers import KINDS, random_geometry, random_prior_info, weights_for
from testbed.tracking import Observation, SensorModel, TargetEKF, gauss_seidel, solve_single_sensor
from testbed.tracking.baselines import gbes, gdc, random_motion
from testbed.tracking.ekf import information_update
from testbed.tracking.geometry import FeasibleCase, project_to_feasible, step_radius
from testbed.tracking.gsr import sensor_info_2x2
from testbed.tracking.models import simulate_measurement
from testbed.tracking.objective import trace_of_inverse
from testbed.tracking.simulation import _TeamSensing
from testbed.tracking.single_sensor import solve_single_sensors

CASES = (FeasibleCase.I, FeasibleCase.II, FeasibleCase.III, FeasibleCase.IV)
WEIGHTS = ([0.25, 2.0], [0.0, 4.0], [0.5, 0.0], [0.0, 0.0])  # d+b, bearing, distance, cannot see


def _instances(rng, count):
    for k in range(count):
        case = CASES[k % 4]
        kind = KINDS[(k // 4) % 3]
        A = random_prior_info(rng, isotropic=(k % 7 == 0))
        a, b = weights_for(kind, rng)
        c, r, rho = random_geometry(case, rng)
        yield A, c, r, rho, a, b


def test_the_batched_solver_has_the_landed_solvers_optimum(rng):
    inst = list(_instances(rng, 1200))
    A = np.array([i[0] for i in inst])
    c = np.array([i[1] for i in inst])
    r = np.array([i[2] for i in inst])
    rho = np.array([i[3] for i in inst])
    w = np.array([[i[4], i[5]] for i in inst])
    batch = solve_single_sensors(A, c, r, rho, w)
    for k, (Ak, ck, rk, rhok, a, b) in enumerate(inst):
        s_old, f_old, case_old = landed.solve(Ak, ck, rk, rhok, a, b)
        assert batch.case[k] == int(case_old)
        # Never worse than the landed solver, and no better than its tie tolerance: the landed
        # eigenvalues lose up to ~1e-9 of the objective where critical points crowd together.
        assert batch.objective[k] <= f_old * (1.0 + 1e-12)
        assert batch.objective[k] >= f_old * (1.0 - 1e-9)
        one = solve_single_sensor(Ak, ck, rk, rhok, a, b)  # the batch is the one-sensor solve, M times
        np.testing.assert_array_equal(batch.s[k], one.s)
        assert batch.objective[k] == one.objective


def test_where_the_optimum_is_a_clear_point_both_solvers_find_the_same_point(rng):
    # Distance+bearing in case I with an anisotropic prior: where the two reach the same value
    # (to 1e-12) they stand at the same point, so they agree on the point, not only its value.
    agree = 0
    for _ in range(200):
        A = random_prior_info(rng)
        c, r, rho = random_geometry(FeasibleCase.I, rng)
        s_old, f_old, _ = landed.solve(A, c, r, rho, 0.5, 2.0)
        new = solve_single_sensor(A, c, r, rho, 0.5, 2.0)
        n = np.linalg.norm(c)
        if abs(new.objective - f_old) <= 1e-12 * f_old:
            np.testing.assert_allclose(new.s, s_old, atol=1e-6 * n)
            agree += 1
    assert agree > 100


def _algorithm_1(A, c, r, rho, w, max_sweeps=4, rel_tol=0.01):
    """Algorithm 1 written out around the public one-sensor solve: what the compiled sweep does."""
    m = c.shape[0]
    s = c.copy()
    infos = [sensor_info_2x2(s[i, 0], s[i, 1], *w[i]) for i in range(m)]
    history = [trace_of_inverse(A + np.sum(infos, axis=0))]
    for _ in range(max_sweeps):
        total = A + np.sum(infos, axis=0)
        for i in range(m):
            folded = total - infos[i]
            s[i] = solve_single_sensor(folded, c[i], r[i], rho[i], *w[i]).s
            infos[i] = sensor_info_2x2(s[i, 0], s[i, 1], *w[i])
            total = folded + infos[i]
        history.append(trace_of_inverse(A + np.sum(infos, axis=0)))
        if abs(history[-2] - history[-1]) < rel_tol * abs(history[-2]):
            break
    return s, history


def _team(rng, m):
    n = rng.uniform(2.5, 25.0, m)
    phi = rng.uniform(-np.pi, np.pi, m)
    c = np.stack([n * np.cos(phi), n * np.sin(phi)], axis=1)
    rho = rng.uniform(0.5, 2.4, m)
    r = np.array([step_radius(float(np.linalg.norm(ci)), rng.uniform(0.3, 3.0)) for ci in c])
    w = np.array([WEIGHTS[k] for k in rng.choice(4, size=m, p=[0.5, 0.2, 0.2, 0.1])])
    return c, r, rho, w


def test_the_compiled_sweep_is_algorithm_1(rng):
    for _ in range(40):
        m = int(rng.integers(1, 30))
        c, r, rho, w = _team(rng, m)
        A = random_prior_info(rng)
        res = gauss_seidel(A, c, r, rho, w)
        s, history = _algorithm_1(A, c, r, rho, w)
        np.testing.assert_allclose(res.s, s, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(res.history, history, rtol=1e-12)
        assert res.sweeps == len(history) - 1


def test_gsr_ends_where_the_landed_gsr_ended(rng):
    # Each sensor's optimum is the landed one's to 1e-9 in value, but where f is flat the two
    # points differ by up to millimetres, and the sensors after it see that as their prior: the
    # sweeps' end points agree to parts per million, not to the last bits.
    for _ in range(60):
        m = int(rng.integers(1, 40))
        c, r, rho, w = _team(rng, m)
        A = random_prior_info(rng)
        res = gauss_seidel(A, c, r, rho, w)
        _, f_old, sweeps_old, _ = landed.gauss_seidel(A, c, r, rho, w)
        assert res.objective == pytest.approx(f_old, rel=1e-5)
        assert res.sweeps == sweeps_old


def test_gbes_and_gdc_are_the_landed_ones(rng):
    for _ in range(30):
        m = int(rng.integers(1, 4))
        c, r, rho, w = _team(rng, m)
        c = c / np.linalg.norm(c, axis=1)[:, None] * rng.uniform(1.0, 6.0, (m, 1))  # cases I-IV
        r = np.minimum(r, np.linalg.norm(c, axis=1))
        A = random_prior_info(rng)
        np.testing.assert_allclose(gbes(A, c, r, rho, w, n_cells=12), landed.gbes(A, c, r, rho, w, n_cells=12),
                                   rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(gdc(A, c, r, rho, w), landed.gdc(A, c, r, rho, w), rtol=0.0, atol=1e-9)


def test_rm_draws_the_landed_points(rng):
    for _ in range(30):
        m = int(rng.integers(1, 20))
        c, r, rho, w = _team(rng, m)
        c = c / np.linalg.norm(c, axis=1)[:, None] * rng.uniform(1.0, 6.0, (m, 1))  # cases I-IV
        r = np.minimum(r, np.linalg.norm(c, axis=1))
        seed = int(rng.integers(1 << 30))
        got = random_motion(c, r, rho, np.random.default_rng(seed), weights=w)
        want = landed.random_motion(c, r, rho, np.random.default_rng(seed), weights=w)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)


def test_the_projection_is_the_landed_one(rng):
    for case in CASES:
        for _ in range(50):
            c, r, rho = random_geometry(case, rng)
            p = c + rng.normal(size=2) * 2.0 * r
            np.testing.assert_allclose(project_to_feasible(p, c, r, rho), landed.project_to_feasible(p, c, r, rho),
                                       rtol=0.0, atol=1e-12)


def _random_observations(rng, x, m):
    models = (
        SensorModel.distance_bearing(rng.uniform(0.05, 2.0), rng.uniform(0.01, 1.0)),
        SensorModel.bearing_only(rng.uniform(0.01, 1.0)),
        SensorModel.distance_only(rng.uniform(0.05, 2.0)),
    )
    obs = []
    for _ in range(m):
        model = models[rng.integers(0, 3)]
        pose = np.r_[x[:2] + rng.uniform(-30.0, 30.0, 2), rng.uniform(-np.pi, np.pi)]
        obs.append(Observation(model, pose, simulate_measurement(model, pose, x[:2] + rng.normal(size=2), rng)))
    return obs


@pytest.mark.parametrize("m", [1, 2, 3, 10, 100, 200])
def test_the_information_form_update_is_the_batch_update(m, rng):
    for _ in range(20):
        L = rng.normal(size=(4, 4))
        P = L @ L.T + rng.uniform(0.01, 1.0) * np.eye(4)
        x = rng.normal(size=4) * 5.0
        obs = _random_observations(rng, x, m)
        ekf = TargetEKF(x, P, 0.1, 1.0)
        ekf.update(obs)
        x_ref, P_ref = landed.ekf_batch_update(x, P, obs)
        np.testing.assert_allclose(ekf.P, P_ref, rtol=1e-9, atol=1e-9 * np.abs(P_ref).max())
        np.testing.assert_allclose(ekf.x, x_ref, rtol=1e-9, atol=1e-9 * (1.0 + np.abs(x_ref).max()))


def test_the_update_wraps_a_bearing_seen_across_pi_as_the_batch_update_does():
    x = np.array([-5.0, 0.01, 0.0, 0.0])
    P = np.diag([1.0, 1.0, 1.0, 1.0])
    sensor = SensorModel.bearing_only(0.05)
    obs = [Observation(sensor, [0.0, 0.0, 0.0], [-np.pi + 0.002]), Observation(sensor, [0.0, 1.0, 0.3], [np.pi - 0.1])]
    x_new, P_new = information_update(x, P, np.array([[0.0, 0.0], [0.0, 1.0]]), np.array([0.0, 0.3]),
                                      np.zeros(2), np.array([-np.pi + 0.002, np.pi - 0.1]), np.zeros(2),
                                      np.full(2, 1.0 / 0.05**2))
    x_ref, P_ref = landed.ekf_batch_update(x, P, obs)
    np.testing.assert_allclose(x_new, x_ref, atol=1e-12)
    np.testing.assert_allclose(P_new, P_ref, atol=1e-12)


def test_a_whole_step_of_measurements_draws_what_sensor_by_sensor_draws():
    team = (SensorModel.distance_bearing(2.0, 0.5**0.5), SensorModel.bearing_only(0.5), SensorModel.distance_only(2.0**0.5))
    xy = np.array([[20.0, 1.0], [18.0, -3.0], [22.0, 4.0]])
    target = np.array([0.3, -0.2])
    got = _TeamSensing(team).observe(xy, target, np.random.default_rng(5))
    rng = np.random.default_rng(5)
    for model, pose, obs in zip(team, xy, got):
        z = simulate_measurement(model, np.r_[pose, 0.0], target, rng)
        np.testing.assert_allclose(obs.z, z, rtol=0.0, atol=1e-12)
        np.testing.assert_array_equal(obs.sensor_pose, np.r_[pose, 0.0])
