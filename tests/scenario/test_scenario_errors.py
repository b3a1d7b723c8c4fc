"""Bad scenario files give an error that names the field and what was expected."""

import textwrap
from pathlib import Path

import pytest

from testbed.scenario import ScenarioError, dump_scenario, load_scenario, validate_scenario

GOOD_ROBOT = "robots: [{id: r0, pose: [1, 1, 0]}]\n"

BAD = [
    ("robots: [{id: r0, pose: [1, 2]}]", r"robots\[0\]\.pose: expected \[x, y, yaw\], got 2 numbers"),
    ("robots: [{id: r0, pose: [1, 2, 0]}, {id: r1, pose: [1, 2, nope]}]", r"robots\[1\]\.pose: expected \[x, y, yaw\], got non-number 'nope'"),
    ("robots: [{id: r0, pose: [1, 2, .nan]}]", r"robots\[0\]\.pose: expected \[x, y, yaw\], got non-finite nan"),
    ("robots: [{id: r0, pose: [1, 2, 0], colour: red}]", r"robots\[0\]\.colour: unknown key"),
    (GOOD_ROBOT + "physics: {hz: fast}", r"physics\.hz: expected a valid integer.*got 'fast'"),
    (GOOD_ROBOT + "physics: {hz: 1000, control_hz: 300}", r"physics\.hz \(1000\) must be a multiple of physics\.control_hz \(300\)"),
    (GOOD_ROBOT + "physics: {solver_iterations: 0}", r"physics\.solver_iterations: expected greater than or equal to 1"),
    (GOOD_ROBOT + "duration_s: -5", r"duration_s: expected greater than 0"),
    (GOOD_ROBOT + "arena: {size_m: [5]}", r"arena\.size_m: expected \[width, height\], got 1 number"),
    (GOOD_ROBOT + "obstacles: [{id: o1, position_m: [1, 1], radius_m: 0}]", r"obstacles\[0\]\.radius_m: expected greater than 0"),
    (GOOD_ROBOT + "obstacles: [{id: o1}]", r"obstacles\[0\]\.position_m: required key is missing"),
    ("robots: [{id: r0, pose: [1, 1, 0], model: {motor: {stall_torque_nm: -1}}}]", r"robots\[0\]\.model\.motor\.stall_torque_nm: expected greater than 0"),
    ("robots: [{id: r0, pose: [1, 1, 0], urdf: tank}]", r"robots\[0\]\.urdf: expected 'robot', 'target' or 'gritsbot'"),
    ("robots: [{id: r0, pose: [1, 1, 0], script: [[1, 0.2]]}]", r"robots\[0\]\.script: .*segment 0: expected \[duration_s, v_mps, omega_radps\], got 2 numbers"),
    ("robots: [{id: r0, pose: [1, 1, 0]}, {id: r0, pose: [2, 2, 0]}]", r"robots\[1\]\.id: duplicate id 'r0'"),
    ("robots: []", r"robots: expected at least one robot"),
    ("seed: 3", r"robots: required key is missing"),
    (GOOD_ROBOT + "outputs: {record_hz: 500}", r"outputs\.record_hz: 500\.0 must not exceed physics\.control_hz \(100\)"),
    ("robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {pairs: {r9: {proximity: false}}}}}]",
     r"robots\[0\]\.agent\.params\.pairs\.r9: no other robot 'r9'"),
    ("robots: [{id: r0, pose: [1, 1, 0], drive: agent, agent: {controller: coverage, params: {pairs: {r0: {k_c: 1}}}}}]",
     r"robots\[0\]\.agent\.params\.pairs\.r0\.k_c: unknown key"),
    ("- just\n- a list", r"expected a mapping at the top level, got list"),
    ("robots: [{id: r0, pose: [1, 1, 0]", r"not valid YAML"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m[:40] for _, m in BAD])
def test_bad_scenario_is_rejected_with_a_clear_message(tmp_path, text, message):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ScenarioError, match=message) as info:
        load_scenario(f)
    assert str(f) in str(info.value), "the message names the file"


def test_missing_file_and_include_cycle(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        load_scenario(tmp_path / "nope.yaml")
    (tmp_path / "a.yaml").write_text("include: b.yaml\n")
    (tmp_path / "b.yaml").write_text("include: a.yaml\n")
    with pytest.raises(ScenarioError, match="include cycle"):
        load_scenario(tmp_path / "a.yaml")


def test_include_and_override_merge_key_by_key(tmp_path):
    (tmp_path / "base.yaml").write_text(textwrap.dedent("""
        name: base
        duration_s: 30
        physics: {hz: 1000, control_hz: 100}
        robot_model: {firmware: {kp: 2.5, ki: 12}}
        robots:
          - {id: r0, pose: [1, 1, 0]}
          - {id: r1, pose: [2, 2, 0], model: {firmware: {ki: 7}}}
    """))
    (tmp_path / "exp.yaml").write_text("include: base.yaml\nname: exp\nphysics: {hz: 500}\n")
    scn = load_scenario(tmp_path / "exp.yaml", ["robots.r1.pose=[3, 3, 0.5]", "robots[0].model.motor.stall_torque_nm=0.3"])
    assert scn.name == "exp" and scn.duration_s == 30
    assert scn.physics.hz == 500 and scn.physics.control_hz == 100
    r0, r1 = scn.robots
    assert (r0.model.firmware.kp, r0.model.firmware.ki) == (2.5, 12)  # from robot_model
    assert (r1.model.firmware.kp, r1.model.firmware.ki) == (2.5, 7)   # own override wins
    assert r0.model.motor.stall_torque_nm == 0.3 and r1.model.motor.stall_torque_nm == 0.25
    assert r1.pose == (3.0, 3.0, 0.5)
    with pytest.raises(ScenarioError, match="no item with id 'r9'"):
        load_scenario(tmp_path / "exp.yaml", ["robots.r9.pose=[0, 0, 0]"])
    with pytest.raises(ScenarioError, match="expected PATH=VALUE"):
        load_scenario(tmp_path / "exp.yaml", ["physics.hz"])


def test_resolved_scenario_round_trips():
    scn = validate_scenario({"seed": 5, "robots": [{"id": "r0", "pose": [1, 2, 3], "script": [[1, 0.1, 0.2]]}],
                             "obstacles": [{"id": "o", "position_m": [1, 1]}]})
    import yaml
    again = validate_scenario(yaml.safe_load(dump_scenario(scn)))
    assert again == scn


def test_every_shipped_scenario_validates():
    root = Path(__file__).resolve().parents[2] / "scenarios"
    files = sorted(f for f in root.rglob("*.yaml") if not f.name.startswith("_"))
    assert files
    for f in files:
        load_scenario(f)
