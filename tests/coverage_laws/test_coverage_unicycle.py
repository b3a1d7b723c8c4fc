"""The unicycle law (T 17), (T 20): hand-computed cases for both heading modes."""

import math

import numpy as np
import pytest

from testbed.coverage import HeadingMode, UnicycleGains, thesis_desired_angle, unicycle_command, wrap_angle


def test_coverage_only_straight_ahead():
    cmd = unicycle_command(0.0, [0.0, 0.0], [1000.0, 0.0], UnicycleGains(k_c=1.5e-4))
    assert cmd.speed_mps == pytest.approx(0.15)
    assert cmd.yaw_rate_radps == pytest.approx(0.0)


def test_avoidance_pushes_against_the_gradient():
    # theta = pi/4, grad v = (-1, 0): w = -k_hat grad = (1.25, 0); u1 = 1.25 cos(pi/4); phi = 0.
    cmd = unicycle_command(math.pi / 4, [-1.0, 0.0], [0.0, 0.0], UnicycleGains(k_hat=1.25, k_omega=2.0))
    assert cmd.speed_mps == pytest.approx(1.25 / math.sqrt(2))
    assert cmd.yaw_rate_radps == pytest.approx(2.0 * -math.pi / 4)


def test_speed_sums_both_parts_and_heading_follows_the_resultant():
    gains = UnicycleGains(k_hat=2.0, k_c=0.5, k_omega=1.0)
    # w = -2 (0, 1) + 0.5 (4, 0) = (2, -2): phi = -pi/4. theta = pi/2: u1 = -2, u2 = -3pi/4.
    cmd = unicycle_command(math.pi / 2, [0.0, 1.0], [4.0, 0.0], gains)
    assert cmd.speed_mps == pytest.approx(-2.0)
    assert cmd.yaw_rate_radps == pytest.approx(-3 * math.pi / 4)
    # Facing phi, the speed is |w| = 2 sqrt(2).
    facing = unicycle_command(-math.pi / 4, [0.0, 1.0], [4.0, 0.0], gains)
    assert facing.speed_mps == pytest.approx(2 * math.sqrt(2))
    assert facing.yaw_rate_radps == pytest.approx(0.0)


def test_heading_error_is_wrapped():
    # w = (-1, 0.001) has heading just under pi; from theta = -pi + 0.1 the short way is -0.1 ...
    cmd = unicycle_command(-math.pi + 0.1, [0.0, 0.0], [-1.0, 1e-3], UnicycleGains(k_c=1.0))
    expected = math.atan2(1e-3, -1.0) - (-math.pi + 0.1) - 2 * math.pi
    assert cmd.yaw_rate_radps == pytest.approx(expected)
    assert abs(cmd.yaw_rate_radps) < 0.2


def test_no_demand_means_no_turn():
    cmd = unicycle_command(1.3, [0.0, 0.0], [0.0, 0.0])
    assert cmd == (0.0, 0.0)


def test_thesis_desired_angle_is_the_line_of_b():
    assert thesis_desired_angle([1.0, 1.0]) == pytest.approx(math.pi / 4)
    assert thesis_desired_angle([-1.0, -1.0]) == pytest.approx(math.pi / 4)   # same line
    assert thesis_desired_angle([-1.0, 1.0]) == pytest.approx(3 * math.pi / 4)
    assert thesis_desired_angle([0.0, 2.0]) == pytest.approx(math.pi / 2)
    assert thesis_desired_angle([3.0, 0.0]) == 0.0
    assert thesis_desired_angle([0.0, 0.0]) == 0.0


def test_thesis_angle_sum_mode():
    gains = UnicycleGains(k_hat=1.0, k_c=1.0, k_omega=2.0, heading_mode="thesis_angle_sum")
    assert gains.heading_mode is HeadingMode.THESIS_ANGLE_SUM
    # phi = pi/4 (b_ap = (1, 1)) + pi/2 (b_c = (0, 2)) = 3 pi / 4; theta = 0.
    cmd = unicycle_command(0.0, [1.0, 1.0], [0.0, 2.0], gains)
    assert cmd.yaw_rate_radps == pytest.approx(2.0 * 3 * math.pi / 4)
    assert cmd.speed_mps == pytest.approx(-1.0 + 0.0)   # the speed law is the same in both modes
    # The sum wraps: 3pi/4 + 3pi/4 = 3pi/2 -> -pi/2.
    cmd = unicycle_command(0.0, [-1.0, 1.0], [-1.0, 1.0], gains)
    assert cmd.yaw_rate_radps == pytest.approx(2.0 * -math.pi / 2)


@pytest.mark.parametrize("angle, wrapped", [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi / 2, -math.pi / 2),
                                            (-7.0, -7.0 + 2 * math.pi), (20.0, 20.0 - 6 * math.pi)])
def test_wrap_angle(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: UnicycleGains(heading_mode="sideways"), "heading_mode must be one of"),
        (lambda: UnicycleGains(k_hat=0.0), "k_hat must be a finite number > 0"),
        (lambda: UnicycleGains(k_omega=-1.0), "k_omega must be a finite number > 0"),
        (lambda: unicycle_command(0.0, [1.0, 2.0, 3.0], [0.0, 0.0]), r"b_ap: expected a finite \(2,\)"),
        (lambda: unicycle_command(0.0, [0.0, 0.0], [np.inf, 0.0]), r"b_c: expected a finite \(2,\)"),
        (lambda: unicycle_command(float("nan"), [0.0, 0.0], [0.0, 0.0]), "theta_rad must be a finite"),
    ],
)
def test_bad_arguments(call, message):
    with pytest.raises(ValueError, match=message):
        call()
