"""arena.walls: static boxes on the arena's edges; a robot driving out meets one (a contact of
kind robot-wall) and stays in; without walls (the default, as the thesis) it leaves."""

import pytest

from testbed.runner import run_scenario
from testbed.scenario import validate_scenario


def _run(tmp_path, walls: bool):
    scn = validate_scenario({"name": "into_the_wall", "duration_s": 4.0, "outputs": {"recording": False},
                             "arena": {"size_m": [5.0, 5.0], "walls": walls},
                             "robots": [{"id": "r0", "pose": [4.3, 2.5, 0.0], "script": [[10, 0.3, 0.0]]}]})
    return run_scenario(scn, tmp_path / str(walls), progress=False)


def test_a_robot_driving_out_meets_the_wall_and_stays_in(tmp_path):
    m = _run(tmp_path, True)
    (c,) = m["contact_events"]
    assert (c["a"], c["b"], c["kind"]) == ("r0", "wall_x1", "robot-wall")
    assert 1.0 < c["t_s"] < 3.0  # 0.7 m minus half the robot at 0.3 m/s
    x = m["final_poses"]["r0"][0]
    assert 4.7 < x < 5.0, "the robot went through the wall"
    assert m["robots"]["r0"]["time_outside_arena_s"] == 0.0


def test_without_walls_it_leaves_the_arena(tmp_path):
    m = _run(tmp_path, False)
    assert m["contact_events"] == []
    assert m["final_poses"]["r0"][0] > 5.0
    assert m["robots"]["r0"]["time_outside_arena_s"] > 0.5
