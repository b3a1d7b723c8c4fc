"""Start poses are checked against the robot's real footprint (read from its URDF)."""

import math

import pytest

from testbed.robot.footprint import footprint_m
from testbed.scenario import ScenarioError, validate_scenario
from testbed.scenario.checks import _Box


def scenario(*robots, obstacles=(), arena=(5.0, 5.0)):
    return {"arena": {"size_m": list(arena)}, "obstacles": list(obstacles),
            "robots": [{"id": f"r{k}", "pose": list(p)} for k, p in enumerate(robots)]}


def test_footprint_from_the_urdf_is_the_one_pybullet_loads():
    from testbed.sim.simulator import Simulator
    scn = validate_scenario(scenario((1, 1, 0)))
    sim = Simulator(scn)
    try:
        assert footprint_m("robot") == pytest.approx(sim.world.geometry.footprint_m)
    finally:
        sim.close()


L, W = footprint_m("robot")


@pytest.mark.parametrize("gap,overlap", [(L + 0.001, False), (L - 0.001, True)])
def test_robots_end_to_end_overlap_only_when_their_bodies_do(gap, overlap):
    a, b = _Box((1, 1, 0), (L, W)), _Box((1 + gap, 1, 0), (L, W))
    assert a.overlaps(b) is overlap and b.overlaps(a) is overlap


def test_rotated_rectangles_use_the_separating_axis_not_circles():
    # Side by side at 0.30 m: their bounding circles (radius 0.21 m) overlap, the bodies do not.
    assert not _Box((1, 1, 0), (L, W)).overlaps(_Box((1, 1 + W + 0.01, 0), (L, W)))
    # A robot turned 45 degrees reaches further along x: its corner touches the other's end.
    reach = (L * math.cos(math.pi / 4) + W * math.sin(math.pi / 4)) / 2
    assert _Box((1, 1, 0), (L, W)).overlaps(_Box((1 + L / 2 + reach - 0.01, 1, math.pi / 4), (L, W)))
    assert not _Box((1, 1, 0), (L, W)).overlaps(_Box((1 + L / 2 + reach + 0.01, 1, math.pi / 4), (L, W)))


def test_obstacle_distance_is_to_the_footprint():
    b = _Box((2, 2, math.pi / 2), (L, W))  # turned: its length lies along y
    assert b.distance_to((2, 2)) == 0.0
    assert b.distance_to((2 + W / 2 + 0.1, 2)) == pytest.approx(0.1)
    assert b.distance_to((2, 2 + L / 2 + 0.1)) == pytest.approx(0.1)


def test_a_valid_tight_layout_is_accepted():
    # Four robots 1 cm apart, one at the arena's edge, an obstacle 1 cm clear.
    validate_scenario(scenario((L / 2 + 0.001, 1, 0), (L * 1.5 + 0.011, 1, 0), (1, 1 + W + 0.01, 0), (4, 4, 0),
                               obstacles=[{"id": "o", "position_m": [4 + L / 2 + 0.11, 4], "radius_m": 0.1}]))


def test_each_problem_names_its_robot():
    with pytest.raises(ScenarioError) as info:
        validate_scenario(scenario((1, 1, 0), (1.1, 1, 0), (3, 3, 0), (4.95, 2, 0),
                                   obstacles=[{"id": "post", "position_m": [3.1, 3], "radius_m": 0.1}]))
    msg = str(info.value)
    assert "(3 problems)" in msg
    assert "robots[1].pose: robot 'r1' overlaps robot 'r0'" in msg
    assert "robots[2].pose: robot 'r2' at (3.00, 3.00) overlaps obstacle 'post'" in msg
    assert "robots[3].pose: robot 'r3' at (4.95, 2.00) does not fit inside the arena" in msg
