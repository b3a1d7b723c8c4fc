"""Bad arguments raise TrackingArgumentError (a ValueError) with a clear message."""

from __future__ import annotations

import numpy as np
import pytest

from testbed.tracking import (
    Observation,
    PlannerOptions,
    SensorModel,
    TargetEKF,
    TrackingArgumentError,
    gauss_seidel,
    next_sensing_location,
    plan_sensing_locations,
    solve_single_sensor,
)
from testbed.tracking.baselines import gbes, random_motion
from testbed.tracking.geometry import boundary_grid, facing_boundary

DB = SensorModel.distance_bearing(1.0, 0.1)


def test_error_is_a_value_error():
    assert issubclass(TrackingArgumentError, ValueError)


def test_sensor_model_needs_a_measurement_and_positive_sigma():
    with pytest.raises(TrackingArgumentError, match="must measure distance, bearing or both"):
        SensorModel()
    with pytest.raises(TrackingArgumentError, match="sigma_d_m must be a finite number > 0"):
        SensorModel.distance_only(-1.0)


def test_single_sensor_argument_checks():
    with pytest.raises(TrackingArgumentError, match="prior_info must be positive definite"):
        solve_single_sensor(-np.eye(2), [3.0, 0.0], 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(TrackingArgumentError, match=r"prior_info must have shape \(2, 2\)"):
        solve_single_sensor(np.eye(3), [3.0, 0.0], 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(TrackingArgumentError, match="rho must be a finite number > 0"):
        solve_single_sensor(np.eye(2), [3.0, 0.0], 1.0, 0.0, 1.0, 1.0)
    with pytest.raises(TrackingArgumentError, match=r"r=5.0 exceeds ‖c‖"):
        solve_single_sensor(np.eye(2), [3.0, 0.0], 5.0, 1.0, 1.0, 1.0)
    with pytest.raises(TrackingArgumentError, match="a must be a finite number >= 0"):
        solve_single_sensor(np.eye(2), [3.0, 0.0], 1.0, 1.0, -1.0, 1.0)


def test_next_sensing_location_checks():
    with pytest.raises(TrackingArgumentError, match=r"sensor_pos must have shape \(2,\)"):
        next_sensing_location(np.eye(2), [1.0, 2.0, 3.0], [0.0, 0.0], 1.0, 1.0, DB)
    with pytest.raises(TrackingArgumentError, match="sensor must be a SensorModel"):
        next_sensing_location(np.eye(2), [5.0, 0.0], [0.0, 0.0], 1.0, 1.0, "lidar")
    with pytest.raises(TrackingArgumentError, match="prior_cov_pos must be symmetric"):
        next_sensing_location([[1.0, 0.5], [0.0, 1.0]], [5.0, 0.0], [0.0, 0.0], 1.0, 1.0, DB)


def test_team_checks():
    c = np.array([[5.0, 0.0], [0.0, 5.0]])
    with pytest.raises(TrackingArgumentError, match=r"weights must be a finite, non-negative \(2, 2\)"):
        gauss_seidel(np.eye(2), c, 1.0, 1.0, [[1.0, 1.0]])
    with pytest.raises(TrackingArgumentError, match="max_sweeps must be an int >= 1"):
        gauss_seidel(np.eye(2), c, 1.0, 1.0, np.ones((2, 2)), max_sweeps=0)
    with pytest.raises(TrackingArgumentError, match=r"rho must be a number or have shape \(2,\)"):
        gauss_seidel(np.eye(2), c, 1.0, [1.0, 1.0, 1.0], np.ones((2, 2)))
    with pytest.raises(TrackingArgumentError, match="GBES is exponential in M"):
        gbes(np.eye(2), np.tile([5.0, 0.0], (6, 1)), 1.0, 1.0, np.ones((6, 2)))
    with pytest.raises(TrackingArgumentError, match="rng must be a numpy.random.Generator"):
        random_motion(c, 1.0, 1.0, rng=42)


def test_planner_checks():
    c = np.array([[5.0, 0.0], [0.0, 5.0]])
    with pytest.raises(TrackingArgumentError, match="method must be one of"):
        plan_sensing_locations(np.eye(2), c, [0, 0], 1.0, 1.0, [DB, DB], method="magic")
    with pytest.raises(TrackingArgumentError, match="sensors must be 2 SensorModel objects"):
        plan_sensing_locations(np.eye(2), c, [0, 0], 1.0, 1.0, [DB])
    with pytest.raises(TrackingArgumentError, match="method 'rm' needs rng"):
        plan_sensing_locations(np.eye(2), c, [0, 0], 1.0, 1.0, [DB, DB], method="rm")
    with pytest.raises(TrackingArgumentError, match=r"visible must be a boolean array of shape \(2,\)"):
        plan_sensing_locations(np.eye(2), c, [0, 0], 1.0, 1.0, [DB, DB], visible=[1, 0])
    with pytest.raises(TrackingArgumentError, match="gdc_step must be a finite number > 0"):
        PlannerOptions(gdc_step=0.0)


def test_ekf_checks():
    with pytest.raises(TrackingArgumentError, match="P0 must be symmetric positive definite"):
        TargetEKF(np.zeros(4), -np.eye(4), 0.1, 1.0)
    with pytest.raises(TrackingArgumentError, match=r"z must have shape \(2,\)"):
        Observation(DB, [0.0, 0.0, 0.0], [1.0])
    ekf = TargetEKF(np.zeros(4), np.eye(4), 0.1, 1.0)
    with pytest.raises(TrackingArgumentError, match=r"observations\[0\] must be an Observation"):
        ekf.update([(DB, [0, 0, 0], [1.0, 0.0])])


def test_geometry_checks():
    with pytest.raises(TrackingArgumentError, match="the boundary is empty"):
        boundary_grid(facing_boundary([0.5, 0.0], 0.2, 2.0), 24)
    with pytest.raises(TrackingArgumentError, match="n_cells must be an int >= 1"):
        boundary_grid(facing_boundary([5.0, 0.0], 1.0, 2.0), 0)
