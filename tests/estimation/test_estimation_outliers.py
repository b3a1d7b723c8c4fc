"""Mocap outliers: an absurd pose, another robot's pose, a jump of the mocap origin. The gate
rejects them (counted), a run of them loses the lock, the robot halts, and the estimator
re-initialises from consistent mocap."""

import math

import numpy as np
import pytest

from testbed.estimation.fusion import AgentEstimator, FusionConfig

TRUE = np.array([1.0, 1.0, 0.3])
DT = 0.01


class Stand:
    """A robot standing still at TRUE, with 100 Hz odometry and a mocap pose per tick."""

    def __init__(self, **config):
        self.est = AgentEstimator(FusionConfig(settle_s=0.05, **config))
        self.rng = np.random.default_rng(0)
        self.t = 0.0
        self.run(20)  # calibrated, tracking

    def tick(self, pose=None):
        self.t += DT
        self.est.add_odometry(self.t, 0, 0, 0.0)
        z = TRUE + self.rng.normal(0, [0.002, 0.002, 0.004]) if pose is None else np.asarray(pose, dtype=float)
        return self.est.add_mocap(self.t, z)

    def run(self, n, pose=None):
        return [self.tick(pose) for _ in range(n)]

    def error_m(self):
        return float(np.hypot(*(self.est.state[:2] - TRUE[:2])))


def test_one_absurd_pose_is_rejected_and_counted():
    s = Stand()
    assert not s.est.calibrating and s.error_m() < 0.01
    assert s.tick([1e30, 1.0, 0.3]) is False
    assert s.est.gate_rejections == 1 and s.error_m() < 0.01
    assert all(s.run(10)), "the real poses that follow are accepted"
    assert not s.est.should_halt(s.t) and not s.est.lock_lost


def test_another_robots_pose_for_a_few_frames_is_rejected():
    s = Stand()
    other = [1.6, 1.0, 0.3]  # a robot 0.6 m away, same heading: only the position gate sees it
    assert s.run(5, other) == [False] * 5
    assert s.est.gate_rejections == 5 and s.est.yaw_rejections == 0
    assert s.error_m() < 0.01
    assert all(s.run(5))


def test_the_gate_threshold_is_the_chi_square_of_the_whole_pose():
    s = Stand()
    # One tick after an accepted pose: S_xx = 0.01^2 + 0.01 s * 0.05^2 (camera + drift).
    sx = math.sqrt(0.01 ** 2 + DT * 0.05 ** 2)
    est = s.est.state
    assert s.tick(est + [3.9 * sx, 0, 0]) is True    # NIS 15.2 < 16.27
    s.run(30)
    est = s.est.state
    assert s.tick(est + [4.2 * sx, 0, 0]) is False   # NIS 17.6
    # The three components add up: 2.5 sigma on each axis is NIS 18.75, rejected.
    s.run(5)
    est = s.est.state
    assert s.tick(est + [2.5 * sx, 2.5 * sx, 2.5 * math.sqrt(0.02 ** 2 + DT * 0.05 ** 2)]) is False


def test_the_gate_widens_with_the_time_since_the_last_accepted_pose():
    s = Stand(relock_after=None)
    s.run(30, [1.25, 1.0, 0.3])  # 0.25 m off for 0.3 s: still rejected (the gate is ~0.11 m wide)
    assert s.est.gate_rejections == 30
    # Without any accepted pose for 2 s the gate is ~0.29 m wide: the same pose now passes.
    for _ in range(170):
        s.t += DT
        s.est.add_odometry(s.t, 0, 0, 0.0)
    assert s.tick([1.25, 1.0, 0.3]) is True


def test_a_run_of_rejections_loses_the_lock_halts_and_relocks_on_consistent_mocap():
    s = Stand(relock_after=50, relock_frames=10)
    # The mocap origin jumps by 0.8 m: every pose is now far from the estimate.
    shifted = TRUE + [0.8, 0.0, 0.0]
    s.run(49, shifted)
    assert not s.est.lock_lost and not s.est.should_halt(s.t)  # 0.49 s: still within halt_after_s
    s.tick(shifted)
    assert s.est.lock_lost and s.est.should_halt(s.t), "50 rejections: the robot must stop"
    accepted = s.run(10, shifted)
    assert accepted == [False] * 9 + [True], "re-initialised on the 10th consistent pose"
    assert s.est.relocks == 1 and not s.est.lock_lost
    np.testing.assert_allclose(s.est.state, shifted, atol=1e-12)
    np.testing.assert_allclose(s.est.covariance, np.eye(3))  # start over with the initial P
    assert not s.est.should_halt(s.t)


def test_inconsistent_poses_do_not_relock():
    s = Stand(relock_after=5, relock_frames=10)
    s.run(5, [3.0, 3.0, 0.3])
    assert s.est.lock_lost
    # Two robots' poses alternating (a marker swapped back and forth): never 10 in a row agree.
    for k in range(40):
        s.tick([3.0, 3.0, 0.3] if k % 2 else [1.0, 1.0, 0.3])
    assert s.est.lock_lost and s.est.relocks == 0 and s.est.should_halt(s.t)


def test_only_rejected_poses_are_as_stale_as_no_mocap():
    s = Stand(relock_after=None)
    t0 = s.t
    s.run(40, [1.0, 1.0, 0.3 + 1.0])  # yaw 1 rad off: the thesis gate rejects each
    assert s.est.yaw_rejections == 40 and not s.est.lock_lost
    assert s.est.mocap_received >= 60
    assert s.est.mocap_age_s(s.t) == pytest.approx(s.t - t0)
    s.run(15, [1.0, 1.0, 1.3])
    assert s.est.should_halt(s.t), "0.55 s without an accepted pose"


def test_gate_off_is_the_thesis_filter():
    s = Stand(gate_chi2=None, relock_after=None)
    assert s.tick([3.0, 1.0, 0.3]) is True  # a 2 m jump is fused, as the thesis's filter does


def fast_turn_seen_late(**config):
    """Turning at 3 rad/s and driving at 0.5 m/s, each pose three frames (30 ms) old when used."""
    est = AgentEstimator(FusionConfig(settle_s=0.05, **config))
    truth, t, history, counts = np.array([1.0, 1.0, 0.0]), 0.0, [], np.zeros(2)
    for k in range(300):
        t += DT
        v, w = (0.5, 3.0) if k >= 20 else (0.0, 0.0)
        truth = truth + [v * math.cos(truth[2]) * DT, v * math.sin(truth[2]) * DT, w * DT]
        history.append(truth.copy())
        counts += np.array([v - w * 0.145, v + w * 0.145]) * DT * est.config.counts_per_m
        est.add_odometry(t, counts[0], counts[1], w)
        seen = history[max(0, len(history) - 4)]
        est.add_mocap(t, np.array([seen[0], seen[1], (seen[2] + math.pi) % (2 * math.pi) - math.pi]))
    return est


def test_a_fast_turn_seen_with_latency_is_not_an_outlier():
    """The gate allows for the motion during the latency: no real pose is rejected..."""
    est = fast_turn_seen_late()
    assert est.gate_rejections == 0 and est.yaw_rejections == 0 and est.relocks == 0
    # ... some of which it would reject without that allowance (0.09 rad behind at 3 rad/s).
    assert fast_turn_seen_late(gate_latency_s=0.0).gate_rejections > 0
