"""What a scenario's messages say when something is wrong or probably not meant: the file and
key a missing include came from, every problem in one pass (an unknown metric among them), one
line for one problem, the flag a bad command-line value came from, and waypoints the robot
cannot reach inside the arena."""

import pytest

from testbed.scenario import ScenarioError, load_scenario, validate_scenario
from testbed.scenario.checks import advisories

ROBOT = "robots: [{id: r0, pose: [1, 1, 0]}]\n"


def _problem_lines(exc: ScenarioError) -> list[str]:
    return [ln.strip() for ln in str(exc).splitlines()[1:]]


def _write(tmp_path, name, text):
    f = tmp_path / name
    f.write_text(text)
    return f


@pytest.mark.parametrize("include,key", [("does_not_exist.yaml", "include"),
                                         ("[base.yaml, does_not_exist.yaml]", r"include\[1\]")])
def test_a_missing_include_names_the_including_file_and_its_key(tmp_path, include, key):
    _write(tmp_path, "base.yaml", ROBOT)
    f = _write(tmp_path, "exp.yaml", f"include: {include}\nname: exp\n")
    with pytest.raises(ScenarioError, match=rf"^{f}: {key}: does_not_exist\.yaml: cannot read scenario file: "
                                            rf"No such file or directory \(looked for {tmp_path / 'does_not_exist.yaml'}\)$"):
        load_scenario(f)


def test_a_missing_file_named_on_the_command_line_is_still_named_alone(tmp_path):
    with pytest.raises(ScenarioError, match=rf"^{tmp_path / 'nope.yaml'}: cannot read scenario file"):
        load_scenario(tmp_path / "nope.yaml")


@pytest.mark.parametrize("other,where", [
    ("physics: {hz: fast}", "physics.hz"),                     # a field error
    ("arena: {size_m: [0.5, 0.5]}", "robots[0].pose"),         # a check across fields
    ("outputs: {record_hz: 500}", "outputs.record_hz"),        # another check across fields
])
def test_an_unknown_metric_is_reported_with_the_other_problems_in_one_pass(other, where):
    data = {"robots": [{"id": "r0", "pose": [1, 1, 0]}],
            "expect": [{"metric": "robots.r0.contacts", "op": "==", "value": 0},
                       {"metric": "robots.r0.contact", "op": "==", "value": 0}]}
    import yaml
    data |= yaml.safe_load(other)
    with pytest.raises(ScenarioError) as info:
        validate_scenario(data)
    lines = _problem_lines(info.value)
    assert "(2 problems)" in str(info.value), str(info.value)
    assert any(ln.startswith(f"{where}: ") for ln in lines), lines
    assert any(ln.startswith("expect[1].metric: no run of this scenario has the metric 'robots.r0.contact'; "
                             "did you mean robots.r0.contacts") for ln in lines), lines


def test_a_metric_is_not_judged_when_what_decides_the_metrics_is_itself_invalid():
    # r0's drive is misspelt: which metrics it has is unknown, so its metric is not called absent.
    with pytest.raises(ScenarioError) as info:
        validate_scenario({"robots": [{"id": "r0", "pose": [1, 1, 0], "drive": "agnet"}],
                           "expect": [{"metric": "robots.r0.agent.halts", "op": "==", "value": 0}]})
    assert "(1 problem)" in str(info.value) and "expect[0]" not in str(info.value), str(info.value)


def test_a_missing_robots_key_is_one_problem_on_one_line():
    with pytest.raises(ScenarioError) as info:
        validate_scenario({"name": "x", "tracking": {"enabled": True}})
    assert _problem_lines(info.value) == ["robots: required key is missing"]


def test_an_empty_robot_list_is_still_refused():
    with pytest.raises(ScenarioError, match=r"robots: expected at least one robot, got an empty list"):
        validate_scenario({"robots": []})


@pytest.mark.parametrize("text,flag,line", [
    ("physics.hzz=500", "--set 'physics.hzz=500'", "physics.hzz: unknown key"),
    ("duration_s=-3.0", "--duration -3", "duration_s: expected greater than 0, got -3.0"),
    # The problem's path is above the flag's, but its message names the value the flag set.
    ("physics.control_hz=300", "--set 'physics.control_hz=300'",
     "physics: physics.hz (1000) must be a multiple of physics.control_hz (300)"),
    # An id in the flag's path is the robot's index in the problem's.
    ("robots.r0.pose=[99, 1, 0]", "--set 'robots.r0.pose=[99, 1, 0]'",
     "robots[0].pose: robot 'r0' at (99.00, 1.00) does not fit inside the arena"),
])
def test_a_bad_command_line_value_blames_its_flag_not_the_file(tmp_path, text, flag, line):
    from testbed.scenario.loader import Override
    f = _write(tmp_path, "good.yaml", ROBOT)
    with pytest.raises(ScenarioError) as info:
        load_scenario(f, [Override(text, flag)])
    head, *lines = str(info.value).splitlines()
    assert head == f"invalid command line for {f} (1 problem)"
    assert len(lines) == 1 and lines[0].strip().startswith(f"{flag}: {line}"), lines


def test_problems_of_the_file_and_of_a_flag_are_each_blamed_on_their_own_source(tmp_path):
    from testbed.scenario.loader import Override
    f = _write(tmp_path, "bad.yaml", ROBOT + "physics: {solver_iterations: 0}\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(f, [Override("duration_s=-3.0", "--duration -3")])
    head, *lines = str(info.value).splitlines()
    assert head == f"{f}: invalid scenario (2 problems, 1 from the command line)"
    assert sorted(ln.strip().split(": ")[0] for ln in lines) == ["--duration -3", "physics.solver_iterations"]


def test_a_plain_override_text_is_not_blamed_on_a_flag(tmp_path):
    # A sweep's own values reach the loader as plain texts: they came from no flag.
    f = _write(tmp_path, "good.yaml", ROBOT)
    with pytest.raises(ScenarioError, match=rf"^{f}: invalid scenario \(1 problem\)\n  duration_s: "):
        load_scenario(f, ["duration_s=-3"])


def _waypoint_robot(params: dict) -> dict:
    return {"id": "r0", "pose": [1, 1, 0], "drive": "agent", "agent": {"controller": "waypoint", "params": params}}


def test_a_waypoint_outside_the_arena_is_valid_but_warned_of():
    scn = validate_scenario({"robots": [_waypoint_robot({"waypoints": [[2, 2], [40, 4], [4, -0.5]]})]})
    assert advisories(scn) == [
        "robots[0].agent.params.waypoints[1] is (40, 4), outside the arena [0, 5] x [0, 5] m: "
        "robot 'r0' drives out of the arena to reach it",
        "robots[0].agent.params.waypoints[2] is (4, -0.5), outside the arena [0, 5] x [0, 5] m: "
        "robot 'r0' drives out of the arena to reach it"]


def test_a_region_reaching_outside_the_arena_is_warned_of_and_one_inside_is_not():
    scn = validate_scenario({"robots": [_waypoint_robot({"region": [0.5, 7.0, 0.5, 4.5]})]})
    assert advisories(scn) == [
        "robots[0].agent.params.region [0.5, 7, 0.5, 4.5] reaches outside the arena [0, 5] x [0, 5] m: "
        "robot 'r0' drives out of the arena to the random waypoints drawn there"]
    inside = validate_scenario({"robots": [_waypoint_robot({"region": [0.0, 5.0, 0.5, 4.5]}),
                                           {"id": "r1", "pose": [3, 3, 0], "drive": "agent",
                                            "agent": {"controller": "waypoint", "params": {"waypoints": [[5, 5], [0, 0]]}}}]})
    assert advisories(inside) == []


def test_waypoints_of_a_robot_that_does_not_run_them_are_not_warned_of():
    # A scripted robot's agent block is never started: its waypoints are not driven.
    robot = _waypoint_robot({"waypoints": [[40, 4]]}) | {"drive": "script"}
    assert advisories(validate_scenario({"robots": [robot]})) == []
