"""From a sweep to its runs: the points, each point's resolved scenario per seed, and its id.

Pure apart from reading the base scenario files. Every run is validated here, before anything
runs, so a sweep that would fail at its 40th run fails now, naming that run's parameters.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..batch import run_cost
from ..expectations.catalogue import metric_problem
from ..scenario import ScenarioError, load_scenario
from ..scenario.loader import Override, dump_scenario
from .spec import SweepError, SweepSpec, read_sweep, scenario_files


@dataclass(frozen=True)
class Point:
    """One combination of the varied parameters (`scenario` is the base file's stem when the
    sweep has several)."""

    index: int
    params: dict[str, Any]
    scenario: Path


@dataclass(frozen=True)
class PlannedRun:
    """One run of a sweep: a point and a seed, with the scenario it resolves to."""

    run_id: str
    point: Point
    seed: int
    overrides: tuple[str, ...]
    scenario_text: str          # the resolved scenario: what `testbed run` is given
    scenario_hash: str          # sha256 of scenario_text: what `--resume` compares
    cost: float = field(compare=False)  # cores it keeps busy (batch.run_cost)


def override(path: str, value: Any) -> str:
    """A `--set` text for any value (JSON is YAML, so lists and strings survive the round trip)."""
    return f"{path}={json.dumps(value)}"


def points(spec: SweepSpec, sweep_file: Path) -> list[Point]:
    """Every point: scenarios x grid x zipped rows x random draws, in that order."""
    files = scenario_files(spec, sweep_file)
    grid = [dict(zip(spec.grid, combo)) for combo in itertools.product(*spec.grid.values())] or [{}]
    n_zip = len(next(iter(spec.zip.values()))) if spec.zip else 0
    zipped = [{p: v[i] for p, v in spec.zip.items()} for i in range(n_zip)] or [{}]
    draws = _draws(spec) or [{}]
    out = []
    for f in files:
        for g, z, r in itertools.product(grid, zipped, draws):
            params = ({"scenario": f.stem} if spec.scenarios else {}) | g | z | r
            out.append(Point(len(out), params, f))
    return out


def _draws(spec: SweepSpec) -> list[dict[str, Any]]:
    if spec.random is None:
        return []
    rng = np.random.default_rng(spec.random.seed)
    rows = []
    for _ in range(spec.random.count):
        row = {}
        for path, d in spec.random.params.items():  # a fixed order: the same file draws the same points
            if d.uniform is not None:
                row[path] = float(rng.uniform(*d.uniform))
            elif d.loguniform is not None:
                row[path] = float(np.exp(rng.uniform(np.log(d.loguniform[0]), np.log(d.loguniform[1]))))
            elif d.integers is not None:
                row[path] = int(rng.integers(d.integers[0], d.integers[1], endpoint=True))
            else:
                row[path] = d.choice[int(rng.integers(len(d.choice)))]
        rows.append(row)
    return rows


def run_id(spec: SweepSpec, point: Point, seed: int, n_points_per_scenario: int) -> str:
    """`exp1-p003-s7`: the scenario when there are several, the point when there are several,
    the seed. Readable, and unique within the sweep."""
    parts = [point.scenario.stem] if spec.scenarios else []
    if n_points_per_scenario > 1:
        parts.append(f"p{point.index % n_points_per_scenario:03d}")
    return "-".join(parts + [f"s{seed}"])


def plan(spec: SweepSpec, sweep_file: Path, extra: list[str] = ()) -> list[PlannedRun]:
    """Every run of the sweep, validated; SweepError lists every run that is not a valid
    scenario, with its parameters and the scenario's problems. `extra`: `--set` texts applied
    to every run after the sweep's own `set` and `recording`, so they win (a shorter duration
    for a quick look, a recording the file turned off)."""
    runs, problems = _plan(spec, sweep_file, extra)
    if problems:
        raise problems_error(sweep_file, problems)
    return runs


def check_sweep(sweep_file: Path, extra: list[str] = ()) -> tuple[SweepSpec, list[PlannedRun]]:
    """Read, validate and plan a sweep file, every problem of the file and of its runs in one
    SweepError. The runs are planned despite the file's own problems when those leave the runs
    as they are (an unknown key, `metrics`, `recording`: see `read_sweep`)."""
    spec, found = read_sweep(sweep_file)
    problems = [f"{loc}: {msg}" for loc, msg in found]
    runs = []
    if spec is not None:
        runs, more = _plan(spec, sweep_file, extra)
        problems += more
    if problems:
        raise problems_error(sweep_file, problems)
    return spec, runs


def problems_error(sweep_file: Path, problems: list[str]) -> SweepError:
    shown = problems[:20] + ([f"... and {len(problems) - 20} more"] if len(problems) > 20 else [])
    # A run's problem spans its scenario's lines: indented as a whole, it stays one item.
    body = "\n".join("  " + p.replace("\n", "\n  ") for p in shown)
    return SweepError(f"{sweep_file}: {len(problems)} problem(s), nothing was run\n{body}")


def _plan(spec: SweepSpec, sweep_file: Path, extra: list[str]) -> tuple[list[PlannedRun], list[str]]:
    pts = points(spec, sweep_file)
    per_scenario = len(pts) // len(scenario_files(spec, sweep_file))
    # The command line's --set last, so that it wins over the file (`--set outputs.recording=true`
    # over a shipped sweep's `recording: false`).
    fixed = [override(p, v) for p, v in spec.set.items()]
    if not spec.recording:
        fixed.append(override("outputs.recording", False))
    fixed += list(extra)
    flags = set(extra)
    runs, problems = [], []
    missing: dict[int, str | None] = {}  # metrics[i]: why no point has it so far (None: one has)
    for pt in pts:
        varied = [override(p, v) for p, v in pt.params.items() if p != "scenario"]
        for seed in spec.seed_list():
            rid = run_id(spec, pt, seed, per_scenario)
            ovs = tuple(fixed + varied + [override("seed", seed)])
            try:
                # A value the command line gave every run is blamed on its flag, not on the sweep.
                scn = load_scenario(pt.scenario, [Override(o, f"--set {o!r}") if o in flags else o for o in ovs])
            except ScenarioError as exc:
                problems.append(f"run {rid} ({_describe(pt.params)}): {exc}")
                # What a run measures is known when the sections that decide it validated:
                # its metrics are judged now, not after the run's own problem is mended.
                scn = exc.partial
            else:
                text = dump_scenario(scn)
                runs.append(PlannedRun(rid, pt, seed, ovs, text, hashlib.sha256(text.encode()).hexdigest(),
                                       run_cost(scn)))
            if scn is not None and seed == spec.seed_list()[0]:  # a run's metrics depend on its point, not its seed
                for i, m in enumerate(spec.metrics or []):
                    if missing.get(i, "") is not None:
                        missing[i] = metric_problem(scn, m)
    problems += [f"metrics[{i}]: {why}" for i, why in sorted(missing.items()) if why is not None]
    return runs, problems


def _describe(params: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in params.items()) or "the base scenario"
