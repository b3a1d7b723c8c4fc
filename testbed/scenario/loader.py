"""Load scenario YAML: includes, command-line overrides, and errors that name the field.

A scenario may start with `include: other.yaml` (a path relative to the including file; a
list is merged in order); the including file's keys override the included ones key by key,
which is how the thesis experiments share one base file and differ in a few values.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from .checks import Parts, problems
from .schema import (Arena, Coverage, Expectation, Mocap, Obstacle, Outputs, Physics, Robot, Runtime, Scenario, Slam,
                     Tracking, deep_merge, describe_error, merge_robot_models)

MAX_INCLUDE_DEPTH = 8


class ScenarioError(ValueError):
    """A scenario file or override is invalid; the message names the file, field and problem.

    ``partial``: when the file read but did not validate, the scenario as far as what decides
    which metrics its runs have validated (see `_catalogue_scenario`), else None; a sweep judges
    its `metrics` against it when no run of a point validates.
    """

    def __init__(self, message: str, partial: Scenario | None = None):
        super().__init__(message)
        self.partial = partial


class SweepFileError(ScenarioError):
    """The file is a sweep file, not a scenario (`testbed validate` checks it as a sweep)."""


@dataclass(frozen=True)
class Override:
    """An `a.b=v` override and the command-line flag that gave it (`--duration -3`), so that a
    problem with its value blames the flag, not the scenario file."""

    text: str
    flag: str


def load_scenario(path: str | Path, overrides: Sequence[str | Override] = ()) -> Scenario:
    """Read, merge includes, apply `a.b=v` overrides, and validate a scenario file.

    A plain text override blames nothing in particular when its value is bad (a sweep's own
    values); an `Override` names its flag in front of each problem it caused."""
    path = Path(path)
    data = _read_with_includes(path, depth=0, chain=())
    given = []
    for o in overrides:
        data, loc = _apply(data, o.text if isinstance(o, Override) else o)
        if isinstance(o, Override):
            given.append((loc, o.flag))
    folder = path.resolve().parent
    return validate_scenario(with_command_dirs(with_python_path(data, folder), folder), source=str(path),
                             given=given)


def with_command_dirs(data: Any, folder: Path) -> Any:
    """Each external robot's ``agent.command_dir`` absolute, against the scenario file's folder
    (default that folder), so the resolved scenario starts the program where the file said."""
    if not isinstance(data, dict) or not isinstance(data.get("robots"), list):
        return data
    robots = []
    for r in data["robots"]:
        a = r.get("agent") if isinstance(r, dict) else None
        if isinstance(a, dict) and a.get("command"):
            d = a.get("command_dir")
            if d is None or isinstance(d, str):
                r = {**r, "agent": {**a, "command_dir": str((folder / (d or ".")).resolve())}}
        robots.append(r)
    return {**data, "robots": robots}


def with_python_path(data: Any, folder: Path) -> Any:
    """``python_path`` as absolute folders, relative entries against the scenario file's
    ``folder``; when absent, ``[folder]`` if a robot names a plug-in by import path (so a
    scenario beside its controller's module finds it, and its resolved copy does too)."""
    if not isinstance(data, dict):
        return data
    given = data.get("python_path")
    if given is None:
        robots = data.get("robots") if isinstance(data.get("robots"), list) else []
        by_path = any(isinstance(r, dict) and isinstance(r.get("agent"), dict)
                      and any(":" in str(r["agent"].get(k, "")) for k in ("controller", "estimator")) for r in robots)
        return {**data, "python_path": [str(folder)]} if by_path else data
    if isinstance(given, str):
        given = [given]
    if isinstance(given, list) and all(isinstance(d, str) for d in given):
        return {**data, "python_path": [str((folder / d).resolve()) for d in given]}
    return data  # not a list of folders: the schema says what is wrong


def validate_scenario(data: Any, source: str = "<scenario>", given: Sequence[tuple[str, str]] = ()) -> Scenario:
    """Validate plain data (as loaded from YAML) into a frozen Scenario; on failure raise one
    ScenarioError that lists every problem, each under its path in the scenario.

    `given`: (path, flag) of each value a command-line flag set; a problem at or below that
    path, or one whose message names it, is put down to the flag."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a mapping at the top level, got {type(data).__name__}")
    from ..plugin.loading import search_path
    folders = data.get("python_path")
    # The fallback checks below build plug-ins by import path too: inside the same search path.
    with search_path(folders if isinstance(folders, list) and all(isinstance(d, str) for d in folders) else ()):
        try:
            return Scenario.model_validate(data)
        except ValidationError as exc:
            found = _problems(exc)
            parts = _valid_parts(data)
            if not any(e["type"] == "problems" and not e["loc"] for e in exc.errors()):
                # Field errors stopped pydantic before the cross-field checks: run those on the
                # sections that are valid on their own, so one pass reports everything.
                seen = set(found)
                found += [pr for pr in problems(parts) if pr not in seen]
            # The scenario's own checks name a missing metric only when nothing else is wrong;
            # which metrics a run has depends on a few sections only, so judge it on those.
            partial = _catalogue_scenario(parts)
            seen = set(found)
            found += [pr for pr in _expectation_paths(data, partial) if pr not in seen]
    raise ScenarioError(_report(source, found, given), partial) from None


def _report(source: str, found: list[tuple[str, str]], given: Sequence[tuple[str, str]]) -> str:
    lines, flagged = [], 0
    for loc, msg in found:
        line = f"{loc}: {msg}" if loc else msg
        flag = next((flag for path, flag in reversed(given) if _caused_by(path, loc, msg)), None)
        if flag is not None:
            line, flagged = f"{flag}: {line}", flagged + 1
        lines.append(line)
    n = f"{len(lines)} problem{'s' * (len(lines) != 1)}"
    if flagged == len(lines):
        head = f"invalid command line for {source} ({n})"
    else:
        head = f"{source}: invalid scenario ({n}{f', {flagged} from the command line' if flagged else ''})"
    return head + "\n  " + "\n  ".join(lines)


def _caused_by(path: str, loc: str, msg: str) -> bool:
    """Whether a problem (loc, msg) is about the value an override set at `path`: at it, below
    it, or naming it (`physics.hz (1000) must be a multiple of physics.control_hz (300)`)."""
    if loc == path or loc.startswith((path + ".", path + "[")):
        return True
    return re.search(rf"(?<![\w.\[\]]){re.escape(path)}(?![\w\[])", msg) is not None


def _problems(exc: ValidationError) -> list[tuple[str, str]]:
    out = []
    for e in exc.errors():
        where = format_loc(e["loc"])
        if e["type"] == "problems":
            out += [(f"{where}.{rel}" if where and rel else where or rel, msg) for rel, msg in e["ctx"]["problems"]]
        else:
            out.append((where, describe_error(e)))
    return out


_SECTIONS = {"physics": Physics, "arena": Arena, "runtime": Runtime, "mocap": Mocap, "coverage": Coverage,
             "tracking": Tracking, "outputs": Outputs, "slam": Slam}


def _valid_parts(data: dict) -> Parts:
    def valid(model, value):
        try:
            return model.model_validate(value)
        except (ValidationError, TypeError):
            return None
    data = merge_robot_models(data)
    parts = Parts()
    for name, model in _SECTIONS.items():
        setattr(parts, name, valid(model, data.get(name, {})))
    d = data.get("duration_s", Scenario.model_fields["duration_s"].default)
    parts.duration_s = float(d) if isinstance(d, (int, float)) and not isinstance(d, bool) and d > 0 else None
    for key, model in (("robots", Robot), ("obstacles", Obstacle)):
        # `robots` has no default: without it nothing is known of the robots, and the checks
        # over the whole list (at least one robot, a sensor for tracking) have nothing to say.
        given = data.get(key, [] if key == "obstacles" else None)
        items = given if isinstance(given, list) else []
        ok = {k: v for k, v in ((k, valid(model, item)) for k, item in enumerate(items)) if v is not None}
        setattr(parts, key, ok)
        setattr(parts, f"all_{key}", isinstance(given, list) and len(ok) == len(items))
    return parts


#: Besides the robots and obstacles, what decides which metrics and series a run has: all that
#: expectations.catalogue reads.
_CATALOGUE_SECTIONS = ("runtime", "mocap", "coverage", "tracking", "slam")


def _catalogue_scenario(parts: Parts) -> Scenario | None:
    """A Scenario built, unchecked, from the sections that validated alone, when all of those
    the metric catalogue reads did (every robot and obstacle among them), else None. The checks
    across sections do not change what a run measures, so its metrics are the real ones."""
    if not (parts.all_robots and parts.robots and parts.all_obstacles) or any(
            getattr(parts, s) is None for s in _CATALOGUE_SECTIONS):
        return None
    given = {s: getattr(parts, s) for s in (*_CATALOGUE_SECTIONS, "physics", "arena", "outputs")}
    return Scenario.model_construct(robots=tuple(parts.robots[k] for k in sorted(parts.robots)),
                                    obstacles=tuple(parts.obstacles[k] for k in sorted(parts.obstacles)),
                                    **{k: v for k, v in given.items() if v is not None})


def _expectation_paths(data: dict, partial: Scenario | None) -> list[tuple[str, str]]:
    """The metric paths of the expectations that validated, judged on `partial` (None: what
    decides the metrics did not validate, so no metric is called absent)."""
    from ..expectations.catalogue import expectation_problems
    entries = data.get("expect")
    if not isinstance(entries, list) or partial is None:
        return []
    good = []
    for k, e in enumerate(entries):
        try:
            good.append((k, Expectation.model_validate(e)))
        except ValidationError:
            continue
    return expectation_problems(partial, good)


def dump_scenario(scn: Scenario) -> str:
    """The fully resolved scenario as YAML: loading it back gives the same Scenario."""
    # libyaml's emitter when present: the same text, ten times faster (a sweep resolves hundreds).
    return yaml.dump(scn.model_dump(mode="json"), Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False)


def format_loc(loc: tuple) -> str:
    """('robots', 2, 'pose') -> 'robots[2].pose'."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _read_with_includes(path: Path, depth: int, chain: tuple[Path, ...], via: tuple[str, str] | None = None) -> dict:
    """`via`: for an included file, where it was named (`exp.yaml: include[1]`) and as what
    (`base.yaml`), which a file that cannot be read is put down to: the typo is there."""
    if depth > MAX_INCLUDE_DEPTH:
        raise ScenarioError(f"{path}: includes nested deeper than {MAX_INCLUDE_DEPTH}")
    resolved = path.resolve()
    if resolved in chain:
        raise ScenarioError(f"{path}: include cycle: {' -> '.join(str(p) for p in (*chain, resolved))}")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        if via is not None:
            where, named = via
            looked = f" (looked for {path})" if str(path) != named else ""
            raise ScenarioError(f"{where}: {named}: cannot read scenario file: {exc.strerror}{looked}") from None
        raise ScenarioError(f"{path}: cannot read scenario file: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a scenario file: not UTF-8 text (byte {exc.start})") from None
    try:
        data = _parse_yaml(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML: {_yaml_problem(exc)}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    if depth == 0 and is_sweep_data(data):
        raise SweepFileError(f"{path}: a sweep file, not a scenario: `testbed sweep {path}` runs it, "
                             f"`testbed validate {path}` checks it")
    includes = data.pop("include", [])
    single = isinstance(includes, str)
    if single:
        includes = [includes]
    if not isinstance(includes, list) or not all(isinstance(i, str) for i in includes):
        raise ScenarioError(f"{path}: include: expected a file name or a list of file names")
    keys = ["include"] if single else [f"include[{k}]" for k in range(len(includes))]
    merged: dict = {}
    for inc, key in zip(includes, keys):
        merged = deep_merge(merged, _read_with_includes(path.parent / inc, depth + 1, (*chain, resolved),
                                                        via=(f"{path}: {key}", inc)))
    return deep_merge(merged, data)


def is_sweep_data(data: dict) -> bool:
    """A sweep file's mapping: it names its base scenario (`scenario`, `scenarios`: keys no
    scenario has) and neither has robots nor includes a file that has them."""
    return ("scenario" in data or "scenarios" in data) and "robots" not in data and "include" not in data


def _parse_yaml(text: str):
    """yaml.safe_load, with libyaml's parser when PyYAML has it: every process of a run reads
    the resolved scenario at start-up, and the pure-Python parser takes 30-90 ms of it. A file
    that does not parse is parsed again by the pure-Python loader, whose messages name the
    problem and its line the way the corpus of bad scenarios expects."""
    loader = getattr(yaml, "CSafeLoader", None)
    if loader is not None:
        try:
            return yaml.load(text, Loader=loader)  # noqa: S506 - CSafeLoader is the safe loader
        except yaml.YAMLError:
            pass
    return yaml.safe_load(text)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line: what is wrong and where (PyYAML's own message spans several)."""
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return f"{getattr(exc, 'problem', None) or exc}{where}"


_STEP = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def apply_override(data: dict, text: str) -> dict:
    """Apply one `a.b[2].c=value` override (value parsed as YAML) to scenario data.

    A list element can also be addressed by its id: `robots.r1.pose=[1, 2, 0]`.
    """
    return _apply(data, text)[0]


def _apply(data: dict, text: str) -> tuple[dict, str]:
    """`apply_override`, and the path it set as problems name it (list items by index:
    `robots[1].pose` for `robots.r1.pose`)."""
    if "=" not in text:
        raise ScenarioError(f"--set {text!r}: expected PATH=VALUE, e.g. physics.hz=500")
    key, _, raw = text.partition("=")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"--set {text!r}: value is not valid YAML: {_yaml_problem(exc)}") from None
    steps = [m.group(1) if m.group(1) is not None else int(m.group(2)) for m in _STEP.finditer(key.strip())]
    if not steps:
        raise ScenarioError(f"--set {text!r}: empty path")
    data = _copy(data)
    node: Any = data
    resolved: list = []
    for k, step in enumerate(steps):
        last = k == len(steps) - 1
        where = format_loc(tuple(steps[: k + 1]))
        if isinstance(node, list):
            idx = _list_index(node, step, where, text)
            resolved.append(idx)
            if last:
                node[idx] = value
            else:
                node = node[idx]
        elif isinstance(node, dict):
            if isinstance(step, int):
                raise ScenarioError(f"--set {text!r}: {where}: not a list")
            resolved.append(step)
            if last:
                node[step] = value
            else:
                node = node.setdefault(step, {})
        else:
            raise ScenarioError(f"--set {text!r}: {where}: cannot descend into a {type(node).__name__}")
    return data, format_loc(tuple(resolved))


def _list_index(node: list, step, where: str, text: str) -> int:
    if isinstance(step, int):
        if not 0 <= step < len(node):
            raise ScenarioError(f"--set {text!r}: {where}: index out of range (list has {len(node)} items)")
        return step
    for i, item in enumerate(node):
        if isinstance(item, dict) and item.get("id") == step:
            return i
    raise ScenarioError(f"--set {text!r}: {where}: no item with id {step!r}")


def _copy(x):
    if isinstance(x, dict):
        return {k: _copy(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_copy(v) for v in x]
    return x
