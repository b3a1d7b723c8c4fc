"""The paper's Monte-Carlo ordering (Z §VI) on a small seeded run: GSR ≈ GBES < GDC < RM."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from testbed.tracking.simulation import PAPER_THREE_SENSORS, PAPER_TWO_SENSORS, monte_carlo, run_episode


@pytest.fixture(scope="module")
def three_sensor_mc():
    return monte_carlo(replace(PAPER_THREE_SENSORS, steps=30), runs=4, seed=1)


def test_ordering_three_heterogeneous_sensors(three_sensor_mc):
    final = {m: float(r["final_trace"].mean()) for m, r in three_sensor_mc.items()}
    assert final["gsr"] == pytest.approx(final["gbes"], rel=0.03)
    assert final["gsr"] < final["gdc"] and final["gbes"] < final["gdc"]
    assert final["gdc"] < final["rm"]
    assert final["rm"] > 2.0 * final["gsr"]  # "much better than RM"


def test_ordering_two_identical_sensors():
    res = monte_carlo(replace(PAPER_TWO_SENSORS, steps=30), runs=3, seed=2, methods=("gsr", "gdc", "rm"))
    final = {m: float(r["final_trace"].mean()) for m, r in res.items()}
    assert final["gsr"] < final["gdc"] < final["rm"]


def test_bearing_only_sensor_closes_in_under_gsr():
    # Z §VI-C: bearing information grows as the distance shrinks, so sensor 2 approaches.
    ep = run_episode(replace(PAPER_THREE_SENSORS, steps=40), "gsr", seed=3)
    dist = np.linalg.norm(ep.sensor_paths[:, :, :] - ep.target_est[:, None, :2], axis=2)
    # The target runs at ≈10 m/s and the sensors at ≤12 m/s: closing 5 m in 4 s is near the limit.
    assert dist[-1, 1] < dist[0, 1] - 5.0
    # The distance-only sensor gains nothing by closing in, and falls behind.
    assert dist[-1, 1] < dist[-1, 2] and dist[-1, 2] > dist[0, 2]
    assert np.all(ep.trace[1:] > 0.0) and np.isfinite(ep.error).all()


def test_runs_are_reproducible_and_methods_share_random_streams():
    a = run_episode(replace(PAPER_TWO_SENSORS, steps=5), "rm", seed=4)
    b = run_episode(replace(PAPER_TWO_SENSORS, steps=5), "rm", seed=4)
    np.testing.assert_array_equal(a.trace, b.trace)
    g = run_episode(replace(PAPER_TWO_SENSORS, steps=5), "gsr", seed=4)
    # Same truth and same starting sensors, different decisions.
    np.testing.assert_array_equal(a.target_true, g.target_true)
    np.testing.assert_array_equal(a.sensor_paths[0], g.sensor_paths[0])
    assert not np.allclose(a.sensor_paths[-1], g.sensor_paths[-1])
