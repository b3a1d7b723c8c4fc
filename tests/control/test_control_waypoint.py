"""Waypoint and idle controllers driving a unicycle integrated here; the registry."""

import math

import numpy as np
import pytest

from testbed.control import registry
from testbed.control.base import STOP, Command, Pose
from testbed.control.idle import Idle, IdleController
from testbed.control.waypoint import RandomWaypoints, Waypoint, WaypointController, WaypointGains, WaypointList


def drive(ctrl, pose, t_end, dt=0.01, omega_bias=0.0, stop_when_finished=True):
    """Integrate a unicycle under ``ctrl``; ``omega_bias`` is an actuator turn-rate offset."""
    x, y, th = pose
    t = 0.0
    path = []
    while t < t_end:
        cmd = ctrl.compute(t, Pose(x, y, th), {})
        assert abs(cmd.v_mps) <= ctrl.gains.v_max_mps + 1e-12
        assert abs(cmd.omega_radps) <= ctrl.gains.omega_max_radps + 1e-12
        w = cmd.omega_radps + (omega_bias if cmd.v_mps != 0.0 or cmd.omega_radps != 0.0 else 0.0)
        x += cmd.v_mps * math.cos(th) * dt
        y += cmd.v_mps * math.sin(th) * dt
        th += w * dt
        t += dt
        path.append((x, y))
        if stop_when_finished and ctrl.finished:
            break
    return (x, y, th), t, np.array(path)


@pytest.mark.parametrize("start_yaw", [0.0, math.pi, -2.0, 7.0])
def test_reaches_goal_from_any_heading(start_yaw):
    goal = (3.0, 1.0)
    ctrl = WaypointController(WaypointList(np.array([goal])))
    (x, y, _), t, _ = drive(ctrl, (1.0, 2.0, start_yaw), 60.0)
    assert ctrl.finished and ctrl.reached == 1
    assert math.hypot(x - goal[0], y - goal[1]) < ctrl.gains.arrive_radius_m
    # Distance 2.24 m at ≤ 0.3 m/s: cannot be faster than 7.5 s; should not dawdle either.
    assert 7.4 < t < 25.0


def test_stops_after_last_waypoint():
    ctrl = WaypointController(WaypointList(np.array([[1.0, 0.0], [1.0, 1.0]])))
    drive(ctrl, (0.0, 0.0, 0.0), 60.0)
    assert ctrl.finished and ctrl.reached == 2
    assert ctrl.compute(100.0, Pose(1.0, 1.0, 0.0), {}) == STOP


def test_cycles_through_list():
    pts = np.array([[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    ctrl = WaypointController(WaypointList(pts, cycle=True))
    drive(ctrl, (0.0, 0.0, 0.0), 60.0, stop_when_finished=False)
    assert not ctrl.finished and ctrl.reached >= 8  # two laps or more


def test_integral_rejects_turn_bias():
    """With a constant actuator turn bias P alone leaves a heading offset; PI does not."""
    goal = np.array([[4.0, 0.0]])
    pi_ctrl = WaypointController(WaypointList(goal), WaypointGains(k_i_per_s2=0.5))
    p_ctrl = WaypointController(WaypointList(goal), WaypointGains(k_i_per_s2=0.0))
    _, t_pi, path_pi = drive(pi_ctrl, (0.0, 0.0, 0.0), 60.0, omega_bias=0.2)
    _, t_p, path_p = drive(p_ctrl, (0.0, 0.0, 0.0), 60.0, omega_bias=0.2)
    assert pi_ctrl.finished and p_ctrl.finished
    # P: steady heading error 0.2/2 = 0.1 rad, the path bows to the side.
    assert np.abs(path_p[:, 1]).max() > 1.5 * np.abs(path_pi[:, 1]).max()


def test_random_waypoints_inside_region_and_reproducible():
    region = (0.5, 4.5, 0.5, 4.5)
    a = RandomWaypoints(region, np.random.default_rng(15), min_step_m=1.0)
    b = RandomWaypoints(region, np.random.default_rng(15), min_step_m=1.0)
    pa = [a.next() for _ in range(200)]
    assert pa == [b.next() for _ in range(200)]
    arr = np.array(pa)
    assert arr[:, 0].min() >= 0.5 and arr[:, 0].max() <= 4.5
    assert arr[:, 1].min() >= 0.5 and arr[:, 1].max() <= 4.5
    assert np.all(np.hypot(*np.diff(arr, axis=0).T) >= 1.0)


def test_random_waypoint_robot_keeps_reaching_targets():
    ctrl = WaypointController(RandomWaypoints((0.5, 4.5, 0.5, 4.5), np.random.default_rng(16)))
    (x, y, _), _, path = drive(ctrl, (2.5, 2.5, 0.0), 120.0)
    assert ctrl.reached >= 5
    assert path[:, 0].min() > 0.2 and path[:, 0].max() < 4.8


def test_idle_and_the_installed_names():
    assert IdleController().compute(0.0, Pose(0, 0, 0), {}) == Command(0.0, 0.0)
    # The built-ins are this project's entry points, found as a user's package's would be.
    assert {"coverage", "idle", "slam", "waypoint"} <= set(registry.available())
    assert isinstance(registry.create("idle"), Idle)
    c = registry.create("waypoint", {"waypoints": [[1.0, 1.0]], "v_max_mps": 0.2})
    assert isinstance(c, Waypoint) and isinstance(c.law, WaypointController) and c.law.gains.v_max_mps == 0.2
    by_path = registry.create("testbed.control.waypoint:Waypoint", {"waypoints": [[1.0, 1.0]], "v_max_mps": 0.2})
    assert type(by_path) is Waypoint and by_path.law.gains == c.law.gains
    r = registry.create("waypoint", {"region": [0, 5, 0, 5]}, rng=np.random.default_rng(0))
    assert isinstance(r.law.source, RandomWaypoints)
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        registry.create("nope")
    with pytest.raises(ValueError, match="v_max: unknown key"):
        registry.create("waypoint", {"waypoints": [[1, 1]], "v_max": 1.0})
    with pytest.raises(ValueError, match="exactly one"):
        registry.create("waypoint", {})
    with pytest.raises(ValueError, match="takes no parameters"):
        registry.create("idle", {"x": 1})


def test_bad_gains_and_sources():
    with pytest.raises(ValueError, match="near_radius_m"):
        WaypointGains(arrive_radius_m=0.2, near_radius_m=0.1)
    with pytest.raises(ValueError, match="v_max_mps"):
        WaypointGains(v_max_mps=-1.0)
    with pytest.raises(ValueError, match=r"\(K, 2\)"):
        WaypointList(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="region"):
        RandomWaypoints((1.0, 0.0, 0.0, 1.0), np.random.default_rng(0))
    with pytest.raises(ValueError, match="finite"):
        Command(float("nan"), 0.0)


def test_goals_from_messages_stop_until_set_and_follow_each_new_goal():
    from testbed.control.registry import create
    c = create("waypoint", {"goals": "messages", "arrive_radius_m": 0.01, "near_radius_m": 0.1}).law
    here = Pose(1.0, 1.0, 0.0)
    assert c.compute(0.0, here, {}) == Command(0.0, 0.0)  # no goal yet: stand still
    assert c.set_goal(1.05, 1.0)
    ahead = c.compute(0.01, here, {})
    assert ahead.v_mps > 0 and abs(ahead.omega_radps) < 1e-9
    assert c.set_goal(0.95, 1.0)  # behind and within the near radius: reverse, do not turn round
    back = c.compute(0.02, here, {})
    assert back.v_mps < 0 and abs(back.omega_radps) < 1e-9
    assert c.compute(0.03, Pose(0.951, 1.0, 0.0), {}) == Command(0.0, 0.0)  # reached: wait for the next
    with pytest.raises(ValueError, match="finite"):
        c.set_goal(float("nan"), 0.0)
    with pytest.raises(ValueError, match="goals: expected 'messages'"):
        create("waypoint", {"goals": "radio"})
    with pytest.raises(ValueError, match="exactly one of"):
        create("waypoint", {"goals": "messages", "waypoints": [[0, 0]]})
    assert not create("idle").set_goal(1.0, 1.0)  # a controller that takes no goals says so
