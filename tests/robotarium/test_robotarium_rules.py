"""The Robotarium's limits and checks as pure functions (testbed.robotarium.rules)."""

import numpy as np
import pytest

from testbed.robotarium.rules import Limits, iteration_errors, random_poses, threshold, uni_to_wheels, wheels_to_uni

LIM = Limits()


def test_the_published_limits():
    assert LIM.max_wheel_radps == pytest.approx(12.5)
    assert LIM.max_angular_radps == pytest.approx(2 * 0.016 / 0.11 * 12.5)


def test_wheel_speeds_and_unicycle_velocities_are_inverse_maps():
    dxu = np.array([[0.1, -0.05, 0.0], [0.5, 2.0, -3.0]])
    assert np.allclose(wheels_to_uni(uni_to_wheels(dxu, LIM), LIM), dxu)
    # Turning left (omega > 0) makes the right wheel the faster one.
    left, right = uni_to_wheels(np.array([[0.1], [1.0]]), LIM)[:, 0]
    assert right > left


def test_threshold_clips_each_wheel_and_keeps_commands_within_the_limits():
    dxu = np.array([[0.3, 0.1, 0.0], [0.0, 0.0, 10.0]])
    out = threshold(dxu, LIM)
    assert np.all(np.abs(uni_to_wheels(out, LIM)) <= LIM.max_wheel_radps + 1e-12)
    assert out[0, 0] == pytest.approx(0.2) and out[1, 0] == pytest.approx(0.0)   # straight: capped at v max
    assert np.allclose(out[:, 1], dxu[:, 1])                                      # within limits: unchanged
    assert out[0, 2] == pytest.approx(0.0) and out[1, 2] == pytest.approx(LIM.max_angular_radps)


def test_the_three_checks_count_as_the_robotarium_counts():
    poses = np.array([[0.0, 0.1, 0.13, 1.7], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    e = iteration_errors(poses, np.zeros((2, 4)), LIM)
    # Pairs (0,1), (1,2) and (0,2) are inside 0.135 m; the fourth robot is outside x_max 1.6.
    assert (e.outside_boundaries, e.too_close, e.actuator_limits) == (1, 3, 0)
    assert iteration_errors(poses[:, 3:], np.array([[0.3], [0.0]]), LIM).actuator_limits == 1
    # The collision circle sits ahead of the axle: facing each other 0.18 m apart they collide,
    # back to back they do not.
    facing = np.array([[0.0, 0.18], [0.0, 0.0], [0.0, np.pi]])
    back = np.array([[0.0, 0.18], [0.0, 0.0], [np.pi, 0.0]])
    assert iteration_errors(facing, np.zeros((2, 2)), LIM).too_close == 1
    assert iteration_errors(back, np.zeros((2, 2)), LIM).too_close == 0


def test_random_poses_are_apart_inside_the_rectangle_and_seeded():
    a = random_poses(12, np.random.default_rng(3), spacing_m=0.3)
    assert a.shape == (3, 12)
    d = np.hypot(a[0][:, None] - a[0][None], a[1][:, None] - a[1][None]) + np.eye(12)
    assert d.min() >= 0.3
    assert np.all(np.abs(a[0]) <= 2.75 / 2) and np.all(np.abs(a[1]) <= 1.75 / 2)
    assert np.array_equal(a, random_poses(12, np.random.default_rng(3), spacing_m=0.3))
    with pytest.raises(ValueError, match="cannot place 50 robots"):
        random_poses(50, np.random.default_rng(0), spacing_m=1.0, tries=200)
