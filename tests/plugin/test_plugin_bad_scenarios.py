"""A scenario whose plug-in cannot be used is refused before anything runs: exit 2, each problem
under its scenario path (the user's file and line where their code raised), nothing written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

LAB = Path(__file__).parent / "lab"


def _scenario(tmp_path, robots, **extra) -> Path:
    doc = {"name": "bad_plugin", "duration_s": 1, "python_path": [str(LAB)], "robots": robots, **extra}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _robot(i, agent):
    return {"id": f"r{i}", "pose": [1.0 + i, 1.0, 0.0], "drive": "agent", "agent": agent}


def _run(path, out):
    return subprocess.run([sys.executable, "-m", "testbed", "run", str(path), "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, timeout=120)


def test_every_plugin_problem_in_one_pass_and_nothing_written(tmp_path):
    path = _scenario(tmp_path, [
        _robot(0, {"controller": "lab_plugins:Missing"}),
        _robot(1, {"controller": "lab_plugins:FailsAt", "params": {"at_s": "soon", "colour": "red"}}),
        _robot(2, {"controller": "lab_plugins:not_a_class"}),
        _robot(3, {"controller": "waypoint", "params": {"waypoints": [[1, 1]]}, "estimator": "nowhere:Filter"}),
    ])
    out = tmp_path / "out"
    p = _run(path, out)
    assert p.returncode == 2, p.stderr
    err = p.stderr
    assert "robots[0].agent.controller: 'lab_plugins:Missing': module 'lab_plugins' has no attribute 'Missing'" in err
    assert "robots[1].agent.params.at_s: expected a valid number" in err
    assert "robots[1].agent.params.colour: unknown key" in err
    assert "robots[2].agent.controller: 'lab_plugins:not_a_class' is a function" in err
    assert "robots[3].agent.estimator: 'nowhere:Filter': no module named 'nowhere'" in err
    assert not out.exists()


def test_a_constructor_that_raises_names_the_robot_and_the_users_line(tmp_path):
    path = _scenario(tmp_path, [_robot(0, {"controller": "lab_plugins:BadInit"})])
    p = _run(path, tmp_path / "out")
    assert p.returncode == 2
    assert "robots[0].agent.controller: lab_plugins.BadInit(...) raised RuntimeError: calibration table not found (" in p.stderr
    assert "lab_plugins.py:" in p.stderr
    assert not (tmp_path / "out").exists()


def test_a_scalar_that_shadows_a_robot_series_is_refused(tmp_path):
    path = _scenario(tmp_path, [_robot(0, {"controller": "lab_plugins:ShadowsASeries"})])
    p = subprocess.run([sys.executable, "-m", "testbed", "validate", str(path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "robots[0].agent.controller: its scalars ['x_m'] are names of the robot's own series" in p.stderr


def test_an_expectation_on_a_plugin_series_is_checked_against_its_declared_scalars(tmp_path):
    robots = [_robot(0, {"controller": "lab_plugins:Recorder"})]
    ok = _scenario(tmp_path, robots, expect=[{"metric": "series.robots.r0.phase", "op": "<", "value": 100}])
    assert subprocess.run([sys.executable, "-m", "testbed", "validate", str(ok)], capture_output=True, timeout=120).returncode == 0
    bad = _scenario(tmp_path, robots, expect=[{"metric": "series.robots.r0.phasee", "op": "<", "value": 100}])
    p = subprocess.run([sys.executable, "-m", "testbed", "validate", str(bad)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "did you mean series.robots.r0.phase," in p.stderr


def test_an_external_robots_declared_controller_gives_its_series_names(tmp_path):
    """An outside program running a plug-in class: the scenario names the class, so expect: may
    name its scalars; without it (idle, the default) there are none to name."""
    ext = {"id": "r0", "pose": [1.0, 1.0, 0.0], "drive": "external"}
    want = [{"metric": "series.robots.r0.phase", "op": "<", "value": 100}]
    ok = _scenario(tmp_path, [{**ext, "agent": {"controller": "lab_plugins:Recorder", "port": 47000}}], expect=want)
    assert subprocess.run([sys.executable, "-m", "testbed", "validate", str(ok)], capture_output=True, timeout=120).returncode == 0
    bare = _scenario(tmp_path, [{**ext, "agent": {"port": 47000}}], expect=want)
    p = subprocess.run([sys.executable, "-m", "testbed", "validate", str(bare)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "series.robots.r0.phase" in p.stderr


def test_a_module_beside_the_scenario_is_found_without_python_path(tmp_path):
    (tmp_path / "mine.py").write_text("from testbed.plugin import Controller, STOP\n"
                                      "class Still(Controller):\n    def step(self, obs, out):\n        return STOP\n")
    doc = {"duration_s": 1, "robots": [_robot(0, {"controller": "mine:Still"})]}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(doc))
    p = subprocess.run([sys.executable, "-m", "testbed", "validate", str(tmp_path / "s.yaml")], capture_output=True,
                       text=True, timeout=120, cwd="/")
    assert p.returncode == 0, p.stderr
