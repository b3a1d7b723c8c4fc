"""A user's own package, installed as users install it (pip, its own pyproject with an entry
point), outside this repository: a scenario names its controller by the entry-point name and by
import path, over UDP and in-process. The agent processes find it as the launcher does: they
inherit its environment (PYTHONPATH here) and working directory."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import yaml

PYPROJECT = """\
[build-system]
requires = ["setuptools>=61"]
build-backend = "setuptools.build_meta"

[project]
name = "lab-laws"
version = "0.1.0"

[project.entry-points."testbed.controllers"]
lab_circle = "lab_laws.circle:Circle"

[tool.setuptools]
packages = ["lab_laws"]
"""

CIRCLE = '''\
from dataclasses import dataclass

from testbed.plugin import Command, Controller


@dataclass(frozen=True)
class Params:
    v_mps: float = 0.15
    omega_radps: float = 0.5


class Circle(Controller):
    """Drives a circle; records the turn rate it asked for."""

    Params = Params
    scalars = ("omega_cmd",)

    def __init__(self, params, setup):
        self.p = params

    def step(self, obs, out):
        out.scalar("omega_cmd", self.p.omega_radps)
        return Command(self.p.v_mps, self.p.omega_radps)
'''


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The package built and installed by pip into a folder of its own (what PYTHONPATH names)."""
    root = tmp_path_factory.mktemp("user")
    pkg = root / "lab-laws"
    (pkg / "lab_laws").mkdir(parents=True)
    (pkg / "pyproject.toml").write_text(PYPROJECT)
    (pkg / "lab_laws" / "__init__.py").write_text("")
    (pkg / "lab_laws" / "circle.py").write_text(CIRCLE)
    target = root / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--target", str(target), str(pkg)], check=True, timeout=300, cwd=root)
    return target


def _scenario(path, transport):
    robots = [{"id": "by_name", "pose": [1.5, 1.5, 0.0], "drive": "agent",
               "agent": {"controller": "lab_circle", "params": {"omega_radps": 0.4}, "settle_s": 0.5}},
              {"id": "by_path", "pose": [3.5, 3.5, 0.0], "drive": "agent",
               "agent": {"controller": "lab_laws.circle:Circle", "settle_s": 0.5}}]
    path.write_text(yaml.safe_dump({"name": "user_package", "duration_s": 3.0, "robots": robots,
                                    "runtime": {"transport": transport},
                                    "expect": [{"metric": "series.robots.by_name.omega_cmd", "op": "==", "value": 0.4}]}))


@pytest.mark.parametrize("transport", ["udp", "inprocess"])
def test_a_scenario_runs_the_users_installed_controller_by_name_and_by_path(installed, tmp_path, transport):
    scn = tmp_path / "s.yaml"
    _scenario(scn, transport)
    env = {**os.environ, "PYTHONPATH": str(installed)}
    p = subprocess.run([sys.executable, "-m", "testbed", "run", str(scn), "--out", str(tmp_path / "out"), "--no-progress"],
                       capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["expectations"]["passed"] == 1
    for rid in ("by_name", "by_path"):
        assert m["robots"][rid]["distance_travelled_m"] > 0.25, rid
        assert m["robots"][rid]["values"]["omega_cmd"]["count"] == 250
    assert m["robots"]["by_path"]["values"]["omega_cmd"]["last"] == 0.5  # its default


def test_without_the_package_the_name_is_unknown(tmp_path):
    scn = tmp_path / "s.yaml"
    _scenario(scn, "inprocess")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    p = subprocess.run([sys.executable, "-m", "testbed", "validate", str(scn)], capture_output=True, text=True,
                       timeout=120, env=env, cwd=tmp_path)
    assert p.returncode == 2
    assert "robots[0].agent.controller: unknown controller 'lab_circle'" in p.stderr
    assert "robots[1].agent.controller: 'lab_laws.circle:Circle': no module named 'lab_laws'" in p.stderr
