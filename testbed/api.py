"""Run a scenario from Python and look at the outcome: what a user's own test needs::

    from testbed.api import run
    result = run("scenarios/thesis/exp4.yaml", out="runs/exp4", duration_s=60)
    assert result.passed, result.report()

With pytest, the `testbed_run` fixture (testbed.pytest_plugin, installed with the package) does
the same into the test's temporary folder. A run here is the same as `testbed run`: the same
outputs, the same expectations, the same exit code in ``result.exit_code``.
"""

from __future__ import annotations

import copy
import difflib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from . import exit_codes
from .expectations.evaluate import FAIL, Outcome, flatten_metrics, measured_value
from .scenario import Scenario, ScenarioError, load_scenario, validate_scenario
from .scenario.loader import apply_override


@dataclass
class RunResult:
    """A finished run: its folder, metrics.json, and its expectations' outcomes."""

    out: Path
    metrics: dict
    expectations: list[Outcome] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        """What `testbed run` exits with for this run (testbed.exit_codes)."""
        return exit_codes.of_run(self.metrics)

    @property
    def passed(self) -> bool:
        """The run finished, and no expectation failed."""
        return self.exit_code == exit_codes.OK

    @property
    def failures(self) -> list[Outcome]:
        return [o for o in self.expectations if o.status == FAIL]

    def metric(self, path: str) -> Any:
        """The value of a metrics.json path (`robots.r1.peak_speed_mps`, a vector's entry
        `final_poses.r1.0`) as an expectation on that path compares it and a sweep tabulates
        it: a list by its length (`robots.r1.contacts`: how many contacts), any other value as
        stored. The stored value itself (the contact events, a whole vector) is in `metrics`.

        Raises KeyError, with the closest names, for a path that is not such a value.
        """
        flat = flatten_metrics(self.metrics)
        if path in flat:
            return measured_value(flat[path])
        # Not a value an expectation could name: say what is there instead, segment by segment.
        node: Any = self.metrics
        for i, part in enumerate(path.split(".")):
            if isinstance(node, dict) and part in node:
                node = node[part]
            elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
                node = node[int(part)]
            else:
                here = ".".join(path.split(".")[:i]) or "the top level"
                keys = list(node) if isinstance(node, dict) else []
                close = difflib.get_close_matches(part, keys, n=3)
                raise KeyError(f"metrics.json has no {path!r}: no {part!r} in {here}"
                               + (f" (did you mean {', '.join(close)}?)" if close else ""))
        what = (f"a mapping ({', '.join(node) or 'empty'})" if isinstance(node, dict)
                else "in a list that is not a vector of numbers")
        raise KeyError(f"{path!r} is {what}, not a value an expectation compares (`testbed metrics SCENARIO` "
                       "lists those; `metrics` holds metrics.json as it is)")

    def series(self, name: str):
        """(t [s], values) of a time series the scenario's expectations kept (DIR/series.npz)."""
        from .expectations.series import load_series
        kept = load_series(self.out / "series.npz") if (self.out / "series.npz").exists() else None
        if kept is None or name not in kept.wanted:
            raise KeyError(f"the run kept no series {name!r}: only those its expectations name are kept "
                           f"({', '.join(kept.names()) if kept else 'none'})")
        return kept(name)

    def report(self) -> str:
        """Every expectation's line, then the run's warnings: what to print when a test fails."""
        lines = [o.line() for o in self.expectations]
        lines += [f"warning: {w}" for w in self.metrics.get("warnings", [])]
        if self.metrics.get("error"):
            lines.insert(0, f"the run failed: {self.metrics['error']}")
        return "\n".join(lines) or "no expectations"


def run(scenario: str | Path | Mapping | Scenario, out: str | Path | None = None, *, duration_s: float | None = None,
        seed: int | None = None, set: Mapping[str, Any] | list[str] | None = None, progress: bool = False) -> RunResult:
    """Run a scenario (a file, plain data as a YAML file holds it, or a Scenario) into `out`
    (default runs/<name>; an earlier run there is replaced) and return its result.

    set: overrides as {"physics.hz": 500} or ["physics.hz=500"], the same as `--set`.
    Raises ScenarioError for a bad scenario and RunError when the run could not start.
    """
    overrides = [f"{k}={json.dumps(v)}" for k, v in set.items()] if isinstance(set, Mapping) else list(set or ())
    if duration_s is not None:
        overrides.append(f"duration_s={duration_s}")
    if seed is not None:
        overrides.append(f"seed={seed}")
    if isinstance(scenario, Scenario):
        scenario = scenario.model_dump(mode="json")
    if isinstance(scenario, Mapping):
        data = copy.deepcopy(dict(scenario))
        for text in overrides:
            data = apply_override(data, text)
        scn = validate_scenario(data)
    else:
        scn = load_scenario(scenario, overrides)
    from .run_folder import prepare_run_folder
    from .runner import run_scenario
    from .runtime.run_signing import key_problem
    problem = key_problem(scn)
    if problem:
        raise ScenarioError(problem)
    out = Path(out) if out is not None else Path("runs") / scn.name
    prepare_run_folder(out, overwrite=True)
    metrics = run_scenario(scn, out, progress=progress)
    outcomes = [Outcome(**r) for r in metrics.get("expectations", {}).get("results", [])]
    return RunResult(out, metrics, outcomes)
