"""Testing a controller of one's own, the two ways docs/controllers.md describes.

A unit test feeds the class hand-made inputs (no run, no sockets: milliseconds); a scenario
test runs it in the loop with the ``testbed_run`` fixture the package installs. Run them with
``pytest examples/smallest``.
"""

import math
from pathlib import Path

import numpy as np

from go_to_point import GoToPoint, Params  # this folder (pytest puts a test file's folder on sys.path)
from testbed.plugin import STOP, Estimate, Observation, Odometry, Outputs, Pose, Setup, hand_made_world

HERE = Path(__file__).parent


def _observe(x_m, y_m, yaw_rad, t_s=1.0):
    return Observation(t_s=t_s, step=round(t_s * 100), estimate=Estimate(Pose(x_m, y_m, yaw_rad), np.eye(3) * 1e-4),
                       mocap=None, odometry=Odometry(0, 0, 0.0, 0.0, ()), peers={})


def _controller(goal=(3.0, 1.0)):
    world = hand_made_world()
    return GoToPoint(Params(goal_m=goal), Setup(world.robots[0], world))


def test_it_heads_for_the_goal_and_records_the_distance():
    out = Outputs(GoToPoint.scalars)
    cmd = _controller().step(_observe(1.0, 1.0, 0.0), out)
    assert cmd.v_mps > 0 and abs(cmd.omega_radps) < 1e-12   # straight ahead: the goal is on +x
    [item] = out.clear()
    assert (item.name, item.value) == ("distance_m", 2.0)


def test_it_turns_towards_a_goal_behind_it_before_driving():
    cmd = _controller().step(_observe(1.0, 1.0, math.pi), Outputs(GoToPoint.scalars))
    assert cmd.v_mps == 0.0 and abs(cmd.omega_radps) > 1.0


def test_it_stops_at_the_goal():
    assert _controller().step(_observe(2.98, 1.01, 0.3), Outputs(GoToPoint.scalars)) == STOP


def test_in_the_loop(testbed_run):
    result = testbed_run(HERE / "go_to_point.yaml", set={"runtime.transport": "inprocess"})
    assert result.passed, result.report()
    assert result.metric("final_poses.r1.0") > 3.4
