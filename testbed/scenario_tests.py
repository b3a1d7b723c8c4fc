"""`testbed test`: every scenario with expectations run as a test, in parallel, with JUnit XML.

Each scenario becomes one `testbed run` (a child process, its own run folder under OUT), so a
crash in one cannot take the others down and each can be opened or rerun alone. Every file is
validated before anything runs. The outcome of a scenario is its run's exit code (the codes of
`testbed run`) and the expectations in its metrics.json.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from . import exit_codes
from .batch import Job, cores, run_cost, run_jobs, testbed_run_argv
from .runtime.run_signing import key_problem
from .scenario import ScenarioError, load_scenario

PASSED, FAILED, ERROR = "passed", "failed", "error"
INPROCESS = "runtime.transport=inprocess"


@dataclass
class Case:
    """One scenario under test."""

    name: str          # the scenario file relative to where it was found, without .yaml
    path: Path
    out: Path
    job: Job | None = None
    status: str = ""
    detail: str = ""
    metrics: dict | None = None
    kept: bool = True  # False once its run folder and log are removed (passed, no --keep-passing)


def find_scenarios(paths: list[Path]) -> list[tuple[str, Path]]:
    """(name, file) of the scenario files under `paths` (files or folders), sorted by name."""
    found = {}
    for p in paths:
        if p.is_dir():
            for f in sorted(p.rglob("*.yaml")):
                found[f"{p.name}/{f.relative_to(p).with_suffix('').as_posix()}"] = f
        else:
            found[p.with_suffix("").name] = p
    return sorted(found.items())


def select(cases: list[tuple[str, Path]], keywords: list[str]) -> list[tuple[str, Path]]:
    """The cases whose name contains any of `keywords` (all when none is given)."""
    return [c for c in cases if not keywords or any(k in c[0] for k in keywords)]


def run_tests(paths: list[Path], out: Path, keywords: list[str], overrides: list[str], workers: float | None,
              junit: Path | None, keep_passing: bool, stream=sys.stderr, inprocess: bool = False) -> int:
    """The `testbed test` command; returns its exit code. inprocess: each scenario that can runs
    with runtime.transport inprocess (a scenario that needs processes is refused it and keeps UDP)."""
    cases, bad = [], []
    for name, f in select(find_scenarios(paths), keywords):
        try:
            scn = load_scenario(f, overrides)
            case_overrides = overrides
            if inprocess and scn.distributed:
                try:
                    scn = load_scenario(f, [*overrides, INPROCESS])
                    case_overrides = [*overrides, INPROCESS]
                except ScenarioError:
                    pass  # it needs a wire or a process of its own: it runs as it is
        except ScenarioError as exc:
            # A file without expectations is not a test; a broken one is only worth failing
            # when it was meant to be one (it says `expect:`) or was named on its own.
            if f in paths or "expect:" in f.read_text(errors="replace"):
                bad.append(str(exc))
            continue
        problem = key_problem(scn)
        if problem and scn.expect:
            bad.append(f"{f}: {problem}")
            continue
        if scn.expect:
            case = Case(name, f, out / name)
            case.job = Job(name, testbed_run_argv(f, case.out, _run_args(case_overrides)), run_cost(scn), out / f"{name}.log")
            cases.append(case)
    if bad:
        print("\n".join(bad), file=stream)
        return exit_codes.BAD_INPUT
    if not cases:
        print(f"no scenario with expectations under {', '.join(map(str, paths))}", file=stream)
        return exit_codes.BAD_INPUT
    budget = float(workers) if workers else float(cores())
    print(f"{len(cases)} scenario tests, {budget:g} cores", file=stream)
    by_job = {id(c.job): c for c in cases}
    width = max(len(c.name) for c in cases)
    done = [0]

    def finished(job: Job) -> None:
        case = by_job[id(job)]
        _judge(case)
        done[0] += 1
        counts = _counts(case)
        print(f"[{done[0]}/{len(cases)}] {case.status.upper():6} {case.name:{width}}  {job.wall_s:6.1f} s  {counts}"
              + (f"  {case.detail}" if case.status != PASSED else ""), file=stream, flush=True)
        if case.status == PASSED and not keep_passing:
            shutil.rmtree(case.out, ignore_errors=True)
            job.log.unlink(missing_ok=True)
            case.kept = False

    from ._signals import interrupts_as_keyboard_interrupt
    interrupted = False
    t0 = time.perf_counter()
    try:
        with interrupts_as_keyboard_interrupt():
            run_jobs([c.job for c in cases], budget, on_done=finished)
    except KeyboardInterrupt:
        interrupted = True
        for c in cases:
            if not c.status:
                c.status, c.detail = ERROR, "interrupted" if c.job.returncode is not None else "not run (interrupted)"
    wall = time.perf_counter() - t0
    print(_table(cases, wall), file=stream)
    if junit:
        write_junit(junit, cases, wall)
    as_code = {PASSED: exit_codes.OK, FAILED: exit_codes.EXPECTATIONS_FAILED, ERROR: exit_codes.RUN_FAILED}
    return exit_codes.of_batch([as_code[c.status] for c in cases], interrupted)


def _run_args(overrides: list[str]) -> list[str]:
    return [a for o in overrides for a in ("--set", o)]


def _judge(case: Case) -> None:
    rc = case.job.returncode
    try:
        case.metrics = json.loads((case.out / "metrics.json").read_text())
    except (OSError, ValueError):
        case.metrics = None
    exp = (case.metrics or {}).get("expectations")
    if rc == exit_codes.OK and exp is not None:
        case.status = PASSED
    elif rc == exit_codes.EXPECTATIONS_FAILED and exp is not None:
        from .expectations.evaluate import Outcome
        case.status = FAILED
        case.detail = "; ".join(Outcome(**r).line() for r in exp["results"] if r["status"] == "fail")
        case.detail += f" (run folder {case.out})"
    else:
        case.status = ERROR
        tail = case.job.log.read_text(errors="replace").strip().splitlines()[-3:] if case.job.log.exists() else []
        case.detail = f"testbed run exited {rc}: " + " | ".join(tail) + f" (log {case.job.log})"


def _counts(case: Case) -> str:
    exp = (case.metrics or {}).get("expectations")
    if not exp:
        return ""
    return f"{exp['passed']} passed, {exp['failed']} failed, {exp['skipped']} skipped"


def _table(cases: list[Case], wall: float) -> str:
    rows = [f"{'scenario':40} {'result':7} {'wall [s]':>8}  expectations"]
    for c in cases:
        rows.append(f"{c.name:40} {c.status:7} {c.job.wall_s:8.1f}  {_counts(c)}")
    n = {s: sum(c.status == s for c in cases) for s in (PASSED, FAILED, ERROR)}
    rows.append(f"{n[PASSED]} passed, {n[FAILED]} failed, {n[ERROR]} errors in {wall:.1f} s")
    return "\n".join(rows)


def write_junit(path: Path, cases: list[Case], wall: float) -> None:
    """JUnit XML as GitLab, GitHub Actions (test reporters) and Jenkins read it: one testsuite,
    one testcase per scenario; a failed expectation is a <failure>, a run that did not finish
    an <error>; the run folder and log in <system-out>, or that they were not kept."""
    suite = ET.Element("testsuite", name="testbed", tests=str(len(cases)),
                       failures=str(sum(c.status == FAILED for c in cases)),
                       errors=str(sum(c.status == ERROR for c in cases)), time=f"{wall:.3f}")
    for c in cases:
        folder, _, leaf = c.name.rpartition("/")
        tc = ET.SubElement(suite, "testcase", classname=(folder or "scenarios").replace("/", "."), name=leaf,
                           file=str(c.path), time=f"{c.job.wall_s:.3f}")
        exp = (c.metrics or {}).get("expectations")
        if c.status == FAILED:
            failed = [r for r in exp["results"] if r["status"] == "fail"]
            el = ET.SubElement(tc, "failure", message=f"{len(failed)} expectation(s) failed", type="expectation")
            el.text = c.detail
        elif c.status == ERROR:
            ET.SubElement(tc, "error", message=c.detail.split(": ", 1)[0], type="run").text = c.detail
        if exp:
            from .expectations.evaluate import Outcome
            lines = [Outcome(**r).line() for r in exp["results"]]
            # A report read later must not send anyone to a folder that is gone.
            where = (f"run folder: {c.out}\nlog: {c.job.log}" if c.kept else
                     "run folder and log not kept: the run passed (--keep-passing keeps them)")
            ET.SubElement(tc, "system-out").text = "\n".join(lines) + "\n" + where
    ET.indent(suite)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)
