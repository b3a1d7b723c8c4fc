"""Shared helpers of the SLAM tests: small models and random, realistic estimates."""

from __future__ import annotations

import numpy as np

from testbed.slam import MotionModel, PlanningModel, RangeBearingSensor, SlamEstimate, predict, update
from testbed.slam.ekf import observations_from_array

MOTION = MotionModel(dt_s=1.0, sigma_speed_mps=0.05, sigma_turn_rate_radps=0.02)
SENSOR = RangeBearingSensor(sigma_range_m=0.5, sigma_bearing_rad=np.deg2rad(1.0))


def model(n_controls: int = 3, sensor: RangeBearingSensor = SENSOR, speed_mps: float = 0.5) -> PlanningModel:
    return PlanningModel.evenly_spaced(MOTION, sensor, speed_mps, 0.3, n_controls)


def mapped_estimate(
    rng: np.random.Generator,
    n_beacons: int = 3,
    steps: int = 8,
    sensor: RangeBearingSensor = SENSOR,
) -> tuple[SlamEstimate, np.ndarray, np.ndarray]:
    """A filter that has mapped random beacons and driven ``steps`` noisy steps.

    Returns ``(estimate, true_pose, true_beacons)``.
    """
    truth = np.array([0.0, -4.5, rng.uniform(-np.pi, np.pi)])
    # Beacons at least 2 m from the start, so that no first range is near zero.
    beacons = np.empty((0, 2))
    while beacons.shape[0] < n_beacons:
        b = rng.uniform(-5.0, 5.0, size=2)
        if np.hypot(*(b - truth[:2])) >= 2.0:
            beacons = np.vstack([beacons, b])
    est = SlamEstimate.initial(truth, np.diag([1e-4, 1e-4, 1e-5]))
    ids = list(range(n_beacons))
    z, seen = SENSOR.simulate(truth, beacons, rng)
    est = update(est, SENSOR, observations_from_array(z, seen, ids))
    for _ in range(steps):
        gamma = rng.uniform(-0.3, 0.3)
        noise = np.array([MOTION.sigma_speed_mps, MOTION.sigma_turn_rate_radps]) * rng.standard_normal(2)
        truth = MOTION.step(truth, 0.5, gamma, noise)
        est = predict(est, MOTION, 0.5, gamma)
        z, seen = sensor.simulate(truth, beacons, rng)
        est = update(est, sensor, observations_from_array(z, seen, ids))
    return est, truth, beacons
