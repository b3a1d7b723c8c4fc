"""Finding and checking plug-ins: by entry-point name and by import path, their parameters and
constructors, and what a scenario author reads when one is wrong."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from pydantic import BaseModel

from testbed.control.waypoint import Waypoint
from testbed.estimation.fusion import ThesisFusion
from testbed.plugin import API_VERSION, Controller, Estimator, PluginError, Setup, available, hand_made_world, load_class
from testbed.plugin.loading import construct, validate_params

LAB = Path(__file__).parent / "lab"


def _setup():
    w = hand_made_world()
    return Setup(w.robots[0], w, np.random.default_rng(0))


def test_the_builtins_are_installed_names_and_import_paths_alike():
    assert {"idle", "waypoint", "coverage", "slam"} <= set(available(Controller))
    assert "thesis_kalman" in available(Estimator)
    assert load_class("waypoint") is load_class("testbed.control.waypoint:Waypoint") is Waypoint
    assert load_class("thesis_kalman", Estimator) is ThesisFusion
    assert API_VERSION == 1 and Waypoint.api_version == 1


def test_a_user_class_by_import_path_on_python_path():
    cls = load_class("lab_plugins:Recorder", Controller, [str(LAB)])
    assert cls.__name__ == "Recorder" and cls.scalars == ("phase", "speed_seen_mps")


@pytest.mark.parametrize("name, message", [
    ("nope", "unknown controller 'nope': not an installed name"),
    ("no_such_module:X", "no module named 'no_such_module'"),
    ("lab_plugins:Missing", "module 'lab_plugins' has no attribute 'Missing'"),
    ("lab_plugins:not_a_class", "is a function, not a subclass of testbed.plugin.Controller"),
    ("lab_plugins:EstimatorFailsAt", "is a class EstimatorFailsAt, not a subclass of testbed.plugin.Controller"),
    ("lab_plugins:Future", "written for plug-in API version 99; this testbed speaks version 1"),
    ("lab_plugins", "an import path is module:Class"),
])
def test_a_controller_that_cannot_be_used_is_named_with_the_reason(name, message):
    with pytest.raises(PluginError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_class(name + ("" if ":" in name or name == "nope" else ":"), Controller, [str(LAB)])


def test_an_estimator_missing_a_method_is_refused():
    with pytest.raises(PluginError, match="does not implement estimate"):
        load_class("lab_plugins:NoEstimate", Estimator, [str(LAB)])


def test_an_error_at_import_names_the_users_file_and_line(tmp_path):
    (tmp_path / "broken_lab.py").write_text("import math\n\nraise RuntimeError('lab config missing')\n")
    (tmp_path / "typo_lab.py").write_text("def f(:\n    pass\n")
    with pytest.raises(PluginError, match=r"RuntimeError: lab config missing \(.*broken_lab.py:3\)"):
        load_class("broken_lab:X", Controller, [str(tmp_path)])
    with pytest.raises(PluginError, match=r"SyntaxError: .*typo_lab.py:1\)"):
        load_class("typo_lab:X", Controller, [str(tmp_path)])
    # A module that imports a missing dependency is not "the module is missing".
    (tmp_path / "needs_dep.py").write_text("import not_installed_anywhere\n")
    with pytest.raises(PluginError, match=r"importing 'needs_dep' raised ModuleNotFoundError: .*not_installed_anywhere"):
        load_class("needs_dep:X", Controller, [str(tmp_path)])


def test_python_path_is_taken_away_again():
    import sys
    load_class("lab_plugins:Recorder", Controller, [str(LAB)])
    assert str(LAB) not in sys.path


def test_parameters_of_a_dataclass_and_of_a_pydantic_model():
    @dataclasses.dataclass(frozen=True)
    class P:
        gain: float
        mode: str = "a"

    class M(BaseModel):
        model_config = {"extra": "forbid"}
        gain: float
        limits: tuple[float, float] = (0.0, 1.0)

    for params in (P, M):
        cls = type("C", (Controller,), {"Params": params, "step": lambda self, o, u: None})
        value, problems = validate_params(cls, {"gain": 2})
        assert problems == [] and value.gain == 2.0
        _, problems = validate_params(cls, {"gain": "high", "extra_knob": 1})
        assert dict(problems).get("extra_knob") == "unknown key"
    _, problems = validate_params(type("C", (Controller,), {"Params": M, "step": None}), {"gain": "x", "limits": [0, "y"]})
    assert sorted(loc for loc, _ in problems) == ["gain", "limits[1]"]


def test_a_constructor_that_raises_is_reported_with_the_users_line():
    cls = load_class("lab_plugins:BadInit", Controller, [str(LAB)])
    with pytest.raises(PluginError, match=r"BadInit\(...\) raised RuntimeError: calibration table not found \(.*lab_plugins.py:\d+\)"):
        construct(cls, None, _setup())


def test_params_must_be_a_model_or_a_dataclass():
    bad = type("Bad", (Controller,), {"Params": dict, "step": lambda self, o, u: None, "__module__": __name__})
    globals()["Bad"] = bad
    with pytest.raises(PluginError, match="Params must be a pydantic model or a dataclass"):
        load_class(f"{__name__}:Bad")
