"""Z §VI-C: "the bearing-only sensor closes in". In the paper's setup (b) it does, at nearly the
rate the kinematics allow: the target moves at 10 m/s and the sensors at most 12 m/s, so no sensor
gets much closer than about 14 m in the 50 steps (5 s) of the study."""

import numpy as np

from testbed.tracking.simulation import PAPER_THREE_SENSORS, closing_in, pursuit_distances


def test_pursuit_bound_drives_straight_at_the_target_and_stops_at_rho():
    target = np.array([[0.0, 0.0]] * 4)
    d = pursuit_distances([5.0, 0.0], target, 2.0, 1.5)
    np.testing.assert_allclose(d, [5.0, 3.0, 1.5, 1.5])
    moving = np.array([[10.0 * k, 0.0] for k in range(4)])  # away at 10 per step, chased at 12
    np.testing.assert_allclose(pursuit_distances([-20.0, 0.0], moving, 12.0, 1.0), [20.0, 18.0, 16.0, 14.0])


def test_the_bearing_only_sensor_closes_in_as_fast_as_pursuit_allows():
    c = closing_in(PAPER_THREE_SENSORS, runs=5, seed=0)
    by = {s["model"]: s for s in c["sensors"]}
    bearing = by["bearing only"]
    d, bound = np.array(bearing["distance_m"]), np.array(bearing["pursuit_m"])
    assert d[-1] < 0.8 * d[0], "it did not close in"
    assert np.all(d >= bound - 1e-9), "closer than driving straight at the true target allows"
    assert d[-1] < 1.1 * bound[-1], "it closes in, but much slower than it could"
    # The others do not: distance information does not grow with closeness, so they move for geometry.
    for other in ("distance only", "distance+bearing"):
        assert by[other]["distance_m"][-1] > 1.5 * by[other]["distance_m"][0], other
