"""docs/controllers.md cannot go stale: its code is the examples' code, the names and defaults
it states are the API's, and what it points to exists."""

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import pytest

from testbed.plugin import Controller, Estimator, Observation, Outputs
from testbed.plugin.loading import GROUPS
from testbed.plugin.outputs import MAX_GRID_CELLS, MAX_POINTS
from testbed.scenario.schema import Runtime

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "controllers.md").read_text()


def _blocks():
    """(excerpt path or None, language, code) of each fenced block."""
    pat = re.compile(r"(?:<!-- excerpt: (\S+) -->\n)?```(\w*)\n(.*?)```", re.S)
    return [(m.group(1), m.group(2), m.group(3)) for m in pat.finditer(DOC)]


def _table_keys(after: str) -> list[str]:
    """The first column's `names` of the first table after the line containing ``after``."""
    rest = "\n" + DOC[DOC.index(after):]
    table = re.search(r"\n(\|.*\|\n)+", rest).group(0)
    rows = [line for line in table.strip().splitlines()[2:]]
    return [k for row in rows for k in re.findall(r"`(\w+)`", row.split("|")[1])]


@pytest.mark.parametrize("path,code", [(p, c) for p, _, c in _blocks() if p], ids=lambda v: str(v)[:40])
def test_each_excerpt_is_the_files_own_text(path, code):
    text = (ROOT / path).read_text()
    assert code in text, f"the block marked as an excerpt of {path} is no longer in it"


def test_every_path_it_names_exists():
    paths = set(re.findall(r"`((?:examples|tools|docs)/[\w/.]+?)`", DOC))
    assert len(paths) >= 8, paths  # the page points at every example and the benchmark
    for path in paths:
        assert (ROOT / path.rstrip("/")).exists(), path


def test_the_class_attributes_and_the_observation_fields_are_the_apis():
    for name in _table_keys("| attribute | default | meaning |"):
        assert hasattr(Controller, name), name
    fields = {f.name for f in dataclasses.fields(Observation)}
    assert set(_table_keys("| field | what |")) == fields


def test_the_entry_point_groups_and_the_limits_it_states():
    assert f'[project.entry-points."{GROUPS[Controller]}"]' in DOC
    assert f'[project.entry-points."{GROUPS[Estimator]}"]' in DOC
    assert f"more than {MAX_POINTS} points or {MAX_GRID_CELLS}" in DOC.replace("\n", " ")
    assert f"`runtime.tick_timeout_s` ({Runtime.model_fields['tick_timeout_s'].default:g} s)" in DOC.replace("\n  ", " ")
    for method in ("scalar", "points", "line_strip", "grid"):
        assert f"out.{method}(" in DOC and hasattr(Outputs, method)
    for method in ("predict", "correct", "estimate"):
        assert f"`{method}(" in DOC and method in Estimator.__abstractmethods__


def test_the_schema_command_it_shows_prints_the_examples_table():
    p = subprocess.run([sys.executable, "-m", "testbed", "schema", "--plugin", "go_to_point:GoToPoint"],
                       cwd=ROOT / "examples" / "smallest", capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "| `goal_m` |" in p.stdout and "distance_m" in p.stdout
