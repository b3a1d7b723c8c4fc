"""The SLAM robot's onboard pieces without sockets: the mission schedule, odometry into the EKF,
the heading controller and the run's scoring."""

from __future__ import annotations

import math

import numpy as np
import pytest

from testbed.control.base import Pose
from testbed.control.slam import SlamController
from testbed.estimation.odometry import COUNTS_PER_M_THESIS
from testbed.slam import MotionModel, PlanningModel, RangeBearingSensor
from testbed.slam.errors import SlamArgumentError
from testbed.slam.onboard import OnboardSlam, planned_path
from testbed.slam.planner import CirclePlanner, GreedyPlanner
from testbed.slam.schedule import SlamSchedule
from testbed.slam.scoring import SlamScore, chi2_quantile

SENSOR = RangeBearingSensor(0.25, math.radians(1.0), min_range_m=0.5)
MODEL = PlanningModel(MotionModel(1.0, 0.025, 0.02), SENSOR, 0.25, (-0.3, 0.0, 0.3))
TICK = 0.01


def test_schedule_starts_at_the_first_period_after_the_calibration_and_ends_inside_the_run():
    s = SlamSchedule.of(52.5, 2.0, 1.0, 100)
    assert (s.first_tick, s.period_ticks, s.steps) == (200, 100, 50)
    assert s.step_at(200) == 0 and s.step_at(5200) == 50 and s.step_at(5300) is None
    assert s.step_at(250) is None and s.step_at(100) is None
    assert s.steps_left(0) == 50 and s.steps_left(50) == 0
    assert SlamSchedule.of(52.5, 2.5, 1.0, 100).first_tick == 300  # the next whole period
    short = SlamSchedule.of(0.5, 2.0, 1.0, 100)
    assert short.steps == -1 and all(short.step_at(k) is None for k in range(50))
    assert SlamSchedule.of(2.01, 2.0, 1.0, 100).steps == 0       # step 0 only: mapped, never moved
    with pytest.raises(SlamArgumentError, match="period_s=0.255 is not a whole number of control periods"):
        SlamSchedule.of(10, 2, 0.255, 100)


def _onboard(planner=None, settle_s=0.3):
    return OnboardSlam(MODEL, planner or GreedyPlanner(MODEL), (1.0, 1.0, 0.0), (1e-4, 1e-4, 1e-5), TICK,
                       COUNTS_PER_M_THESIS, settle_s)


def _drive(slam, t0, seconds, v, w, counts, bias=0.0):
    """Feed odometry of a robot driving (v, w) exactly; returns the cumulative counts."""
    n = round(seconds / TICK)
    for k in range(1, n + 1):
        counts += v * TICK * COUNTS_PER_M_THESIS
        slam.add_odometry(t0 + k * TICK, counts, counts, [w + bias] * 10)
    return counts


def test_odometry_stands_still_while_calibrating_then_integrates_the_arc():
    slam = _onboard(settle_s=0.3)
    c = _drive(slam, 0.0, 0.25, 0.0, 0.0, 0.0, bias=0.02)   # standing: the bias is the gyro's zero
    assert slam.calibrating
    c = _drive(slam, 0.25, 0.06, 0.0, 0.0, c, bias=0.02)    # settle_s after the first sample
    assert not slam.calibrating and slam.predictions == 0
    assert slam.gyro.zero_radps == pytest.approx(0.02)
    _drive(slam, 0.31, 2.0, 0.25, 0.2, c, bias=0.02)
    # An exact arc of radius 1.25 m over 2 s (counts are quantised to whole encoder counts in
    # the robot; here they are exact, so only the tick discretisation is left).
    th = 0.4
    want = [1.0 + 1.25 * math.sin(th), 1.0 + 1.25 * (1 - math.cos(th)), th]
    np.testing.assert_allclose(slam.estimate.pose, want, atol=2e-3)
    np.testing.assert_allclose(slam.dead_reckoning, slam.estimate.pose, atol=1e-12)  # no beacon yet: the same
    # The per-tick noise is scaled so that a period's variance is the period model's.
    m1 = slam._motion(1)
    assert m1.sigma_turn_rate_radps**2 * m1.dt_s == pytest.approx(MODEL.motion.sigma_turn_rate_radps**2 * MODEL.motion.dt_s)


def test_beacons_update_and_a_first_range_at_or_below_zero_waits():
    slam = _onboard()
    slam.add_odometry(0.0, 0, 0, [0.0])
    slam.add_beacons([(0, 2.0, 0.5), (1, -0.1, 0.0)])
    assert slam.estimate.beacon_ids == (0,) and slam.deferred_initialisations == 1
    slam.add_beacons([(0, 2.0, 0.5), (1, 1.2, 0.0)])
    assert slam.estimate.beacon_ids == (0, 1)
    d = slam.plan(10)
    assert d.turn_rate_radps in MODEL.turn_rates_radps and d.plan_time_s >= 0 and d.plan.objective > 0


def test_planned_path_follows_the_process_model():
    path = planned_path((0.0, 0.0, 0.0), (0.3, 0.3), MODEL.motion, 0.25)
    assert path.shape == (3, 3)
    np.testing.assert_allclose(path[1], [0.25 * math.cos(0.3), 0.25 * math.sin(0.3), 0.3])
    np.testing.assert_allclose(path[2, 2], 0.6)


def test_controller_follows_the_planned_heading():
    c = SlamController(k_heading_per_s=2.0)
    assert c.compute(0.0, Pose(0, 0, 0), {}).v_mps == 0.0          # no plan: stand still
    c.set_plan(10.0, 0.5, 0.3, 0.25)
    cmd = c.compute(10.5, Pose(0, 0, 0.5 + 0.15), {})                # on the planned heading
    assert cmd.v_mps == 0.25 and cmd.omega_radps == pytest.approx(0.3)
    cmd = c.compute(10.5, Pose(0, 0, 0.5), {})                       # turned too little: more
    assert cmd.omega_radps == pytest.approx(0.3 + 2.0 * 0.15)
    c.set_plan(0.0, math.pi - 0.05, 0.0, 0.25)
    assert c.compute(0.0, Pose(0, 0, -math.pi + 0.05), {}).omega_radps == pytest.approx(-0.2)  # wrapped
    c.stop()
    assert c.compute(11.0, Pose(0, 0, 0), {}).omega_radps == 0.0
    with pytest.raises(ValueError, match="k_heading_per_s must be finite and >= 0"):
        SlamController(-1.0)


def test_scoring_by_hand():
    score = SlamScore(np.array([[2.0, 1.0], [0.0, 3.0]]), ["a", "b"])
    P = np.diag([0.04, 0.04, 0.01, 0.25, 0.25])
    row = score.add(3, 5.0, (1,), (0.1, 0.0, 0.1, 0.0, 2.5), P, (0.0, 0.0, 0.0), (0.3, 0.4, 0.0), 0.002, 0.01, (0.3,))
    # errors: robot 0.1 m, yaw 0.1 rad, beacon b 0.5 m; NEES = 0.01/0.04 + 0.01/0.01 + 0.25/0.25
    assert row["robot_error_m"] == pytest.approx(0.1) and row["beacon_rms_error_m"] == pytest.approx(0.5)
    assert row["nees"] == pytest.approx(0.25 + 1.0 + 1.0) and row["dof"] == 5
    assert row["dead_reckoning_error_m"] == pytest.approx(0.5)
    assert row["trace_per_state"] == pytest.approx(np.trace(P) / 5)
    bad = P.copy()
    bad[0, 0] = -1.0
    assert score.add(4, 6.0, (1,), (0, 0, 0, 0, 3), bad, (0, 0, 0), (0, 0, 0), None, 0.0, ()) is None
    s = score.summary()
    assert s["reports"] == 1 and s["reports_rejected"] == 1 and s["final_beacons"]["b"]["true_m"] == [0.0, 3.0]
    assert s["plan_time_per_step_s"]["steps_planned"] == 1


def test_chi2_quantile_close_to_the_tables():
    # Tables: chi-square 99 % points for 3, 9 and 17 degrees of freedom.
    for dof, table in ((3, 11.345), (9, 21.666), (17, 33.409)):
        assert chi2_quantile(0.99, dof) == pytest.approx(table, rel=0.01)


def test_onboard_argument_errors():
    with pytest.raises(SlamArgumentError, match="needs a PlanningModel and a Planner"):
        OnboardSlam(MODEL, object(), (0, 0, 0), (1, 1, 1), TICK, 600, 1.0)
    with pytest.raises(SlamArgumentError, match="tick_s must be a finite number > 0"):
        OnboardSlam(MODEL, CirclePlanner(0.1), (0, 0, 0), (1, 1, 1), 0.0, 600, 1.0)
