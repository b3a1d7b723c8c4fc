"""The agent estimator: calibration, Kalman fusion of a driven robot, gating, halt."""

import math

import numpy as np
import pytest

from testbed.estimation.fusion import AgentEstimator, FusionConfig
from testbed.estimation.odometry import COUNTS_PER_M_THESIS


class Robot:
    """A true unicycle with encoders (quantised counts) and a biased gyro."""

    def __init__(self, x, y, th, gyro_bias, rng):
        self.x, self.y, self.th = x, y, th
        self.left = self.right = 0.0
        self.bias, self.rng = gyro_bias, rng

    def move(self, v, w, dt, track=0.3):
        self.left += (v - w * track / 2) * dt * COUNTS_PER_M_THESIS
        self.right += (v + w * track / 2) * dt * COUNTS_PER_M_THESIS
        self.x += v * math.cos(self.th) * dt
        self.y += v * math.sin(self.th) * dt
        self.th += w * dt

    def sensors(self, w):
        return math.floor(self.left), math.floor(self.right), w + self.bias + self.rng.normal(0, 0.005)

    def mocap(self, sigma=0.002):
        yaw = math.atan2(math.sin(self.th), math.cos(self.th)) + self.rng.normal(0, 0.005)
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        return np.array([self.x + self.rng.normal(0, sigma), self.y + self.rng.normal(0, sigma), yaw])


def _run(est, robot, t_end, v_of_t, w_of_t, mocap=lambda t: True, t0=0.0, dt=0.001):
    steps = int(round((t_end - t0) / dt))
    for k in range(steps):
        t = t0 + k * dt
        v, w = (0.0, 0.0) if est.calibrating else (v_of_t(t), w_of_t(t))
        robot.move(v, w, dt)
        est.add_odometry(t + dt, *robot.sensors(w))
        if k % 10 == 9 and mocap(t + dt):
            est.add_mocap(t + dt, robot.mocap())
    return t0 + steps * dt


def test_calibration_then_tracking_a_driven_robot():
    rng = np.random.default_rng(12)
    robot = Robot(1.0, 1.5, 3.0, gyro_bias=0.05, rng=rng)
    est = AgentEstimator()
    assert est.calibrating and est.should_halt(0.0)
    t = _run(est, robot, 6.5, lambda t: 0.0, lambda t: 0.0)
    assert not est.calibrating
    assert est.gyro.zero_radps == pytest.approx(0.05, abs=0.002)
    np.testing.assert_allclose(est.state[:2], [1.0, 1.5], atol=0.01)
    assert est.calibration_poses > 0 and est.updates > 0
    # Drive a circle through the ±π cut several times.
    t = _run(est, robot, t + 40.0, lambda t: 0.25, lambda t: 0.6, t0=t)
    err_xy = math.hypot(est.state[0] - robot.x, est.state[1] - robot.y)
    assert err_xy < 0.03
    assert est.state[2] == pytest.approx(robot.th, abs=0.03)  # unwrapped: many turns
    assert robot.th > 6 * math.pi
    assert est.yaw_rejections == 0
    assert -math.pi < est.pose.yaw_rad <= math.pi


@pytest.mark.parametrize("calibrated", [True, False])
def test_gyro_calibration_stops_heading_drift(calibrated):
    """Dead reckoning alone for 10 s: the calibrated zero keeps θ; without it the bias drifts θ."""
    rng = np.random.default_rng(13)
    robot = Robot(0.0, 0.0, 0.0, gyro_bias=0.05, rng=rng)
    est = AgentEstimator(FusionConfig(settle_s=0.6))
    est.add_mocap(0.0, np.array([0.0, 0.0, 0.0]))
    t = _run(est, robot, 0.7, lambda t: 0.0, lambda t: 0.0, mocap=lambda t: False)
    if not calibrated:
        est.gyro.zero_radps = 0.0
    _run(est, robot, t + 10.0, lambda t: 0.2, lambda t: 0.0, mocap=lambda t: False, t0=t)
    drift = abs(est.state[2] - robot.th)
    if calibrated:
        assert drift < 0.05
    else:
        assert drift == pytest.approx(0.05 * 10.0, rel=0.1)


def test_mocap_pulls_drifted_estimate_back():
    rng = np.random.default_rng(14)
    robot = Robot(2.0, 2.0, 0.0, gyro_bias=0.0, rng=rng)
    est = AgentEstimator(FusionConfig(settle_s=0.3))
    t = _run(est, robot, 0.5, lambda t: 0.0, lambda t: 0.0)
    # Wheel slip: the true robot is pushed 0.1 m sideways; odometry does not see it.
    robot.y += 0.1
    t = _run(est, robot, t + 5.0, lambda t: 0.0, lambda t: 0.0, t0=t)
    assert est.state[1] == pytest.approx(robot.y, abs=0.01)


def test_yaw_jump_rejected_and_counted():
    est = AgentEstimator(FusionConfig(settle_s=0.01))
    est.add_mocap(0.0, np.array([1.0, 1.0, math.pi - 0.02]))
    for k in range(20):
        est.add_odometry(0.001 * k, 0, 0, 0.0)
    assert not est.calibrating
    # Across the cut but close: accepted, unwrapped.
    assert est.add_mocap(0.03, np.array([1.0, 1.0, -math.pi + 0.01]))
    assert est.state[2] > math.pi - 0.02
    # A 0.5 rad jump: rejected, estimate unchanged, counted.
    before = est.state
    assert not est.add_mocap(0.04, np.array([1.0, 1.0, math.pi - 0.5]))
    np.testing.assert_array_equal(est.state, before)
    assert (est.updates, est.yaw_rejections) == (1, 1)


def test_untracked_and_halt_after_500_ms():
    """The halt rule is on the newest *accepted* pose: a stream that keeps coming but without a
    usable pose of this robot is as stale as a silent one (the thesis counted any packet)."""
    est = AgentEstimator(FusionConfig(settle_s=0.01))
    assert est.mocap_age_s(1.0) == math.inf
    est.add_mocap(0.0, np.array([1.0, 1.0, 0.3]))
    for k in range(20):
        est.add_odometry(0.001 * k, 0, 0, 0.0)
    assert not est.should_halt(0.4)
    est.add_mocap(0.4, None)
    assert est.mocap_unusable == 1 and est.mocap_received == 2
    assert est.mocap_age_s(0.45) == pytest.approx(0.45)
    assert not est.should_halt(0.5) and est.should_halt(0.51)
    est.add_mocap(1.0, np.array([np.nan, np.nan, np.nan]))
    assert est.mocap_unusable == 2 and est.should_halt(1.0)
    est.add_mocap(1.01, np.array([1.0, 1.0, 0.3]))
    assert not est.should_halt(1.01)
