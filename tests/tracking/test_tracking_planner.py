"""Team entry point in the global frame, and an agent-style loop (robot experiment, Z §VII)."""

from __future__ import annotations

import numpy as np
import pytest

from testbed.tracking import (
    METHODS,
    Observation,
    SensorModel,
    TargetEKF,
    constant_velocity_model,
    plan_from_ekf,
    plan_sensing_locations,
)
from testbed.tracking.geometry import is_feasible
from testbed.tracking.models import simulate_measurement

TEAM = (
    SensorModel.distance_bearing(2.0, 0.7),
    SensorModel.bearing_only(0.5),
    SensorModel.distance_only(1.4),
)


@pytest.mark.parametrize("method", METHODS)
def test_every_method_respects_both_constraints_in_the_global_frame(method):
    P = np.array([[3.0, 0.5], [0.5, 1.0]])
    target = np.array([10.0, -4.0])
    sensors = target + np.array([[6.0, 1.0], [-2.0, 2.5], [0.5, -9.0]])
    plan = plan_sensing_locations(
        P, sensors, target, 1.2, 2.0, TEAM, method=method, rng=np.random.default_rng(0)
    )
    assert plan.positions.shape == (3, 2) and plan.method == method
    for i in range(3):
        c = sensors[i] - target
        r = min(1.2, np.linalg.norm(c))
        assert is_feasible(plan.positions[i] - target, c, r, 2.0, tol_m=1e-9)
    assert 0.0 < plan.objective < np.trace(P)


def test_nobody_sees_the_target_so_everybody_closes_in():
    P = np.eye(2)
    target = np.array([1.0, 1.0])
    sensors = np.array([[11.0, 1.0], [1.0, -9.0], [1.0, 3.5]])
    plan = plan_sensing_locations(P, sensors, target, 1.5, 2.0, TEAM, visible=np.zeros(3, bool))
    np.testing.assert_allclose(plan.positions, [[9.5, 1.0], [1.0, -7.5], [1.0, 3.0]], atol=1e-12)
    assert plan.objective == pytest.approx(2.0)  # no information: the prior trace


def test_agent_loop_tracks_the_robot_experiment_target():
    # Z §VII: δt = 0.5 s, v_max = 0.12 m/s, ρ = 1 m, σ_d = 0.05 m, σ_θ = 0.05 rad, 30 s.
    rng = np.random.default_rng(5)
    dt, q = 0.5, 1e-4
    phi, qd = constant_velocity_model(dt, q)
    L = np.linalg.cholesky(qd)
    team = (SensorModel.distance_bearing(0.05, 0.05),) * 2
    sensors = np.array([[0.20, 1.69], [2.34, 0.17]])
    x = np.array([0.23, 0.16, 0.05, 0.01])
    ekf = TargetEKF(np.zeros(4), np.diag([1.0, 1.0, 0.01, 0.01]), dt, q)
    errors, rho_kept = [], []
    for _ in range(60):
        ekf.predict()
        plan = plan_from_ekf(ekf, sensors, 0.12 * dt, 1.0, team)
        step = np.linalg.norm(plan.positions - sensors, axis=1)
        assert np.all(step <= 0.12 * dt + 1e-12)
        for c, new in zip(sensors - ekf.position, plan.positions - ekf.position):
            n, r = np.linalg.norm(c), min(0.12 * dt, np.linalg.norm(c))
            if n + r >= 1.0:
                rho_kept.append(np.linalg.norm(new))
            else:  # case IV: the target came too close; back straight off by r
                np.testing.assert_allclose(new, c * (n + r) / n, atol=1e-12)
        sensors = plan.positions
        x = phi @ x + L @ rng.standard_normal(4)
        poses = np.c_[sensors, np.zeros(2)]
        ekf.update([Observation(s, p, simulate_measurement(s, p, x[:2], rng)) for s, p in zip(team, poses)])
        errors.append(np.linalg.norm(ekf.position - x[:2]))
    assert min(rho_kept) >= 1.0 - 1e-9
    # Paper: error from 0.28 m down to ≈0.04 m, below 0.05 m most of the run; σ ≈ 0.02 m per axis.
    assert np.median(errors[10:]) < 0.06
    assert np.sqrt(np.diag(ekf.position_cov)).max() < 0.05
