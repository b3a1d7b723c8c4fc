"""`testbed sweep`: plan every run, skip the finished ones when resuming, run the rest, and
tabulate.

The output folder:
  sweep.yaml            the sweep file as given
  plan.json             every run: id, point, parameters, seed, scenario hash
  scenarios/<id>.yaml   each run's resolved scenario (`testbed run` it to redo that run alone)
  runs/<id>/            each run's ordinary run folder
  logs/<id>.log         each run's output
  results.csv           one row per run, rewritten as runs finish (an interrupted sweep keeps its table);
                        wall_s is the run's `testbed run` process, start to exit
  summary.json          per point: the spread over seeds of every numeric metric
  summary.png           the chosen metrics against the varied parameter
  summary.md            the summary as a Markdown table (mean ± sd over seeds, and the range)
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time
from pathlib import Path

from .. import exit_codes
from ..scenario import ScenarioError, dump_scenario, load_scenario
from ..batch import cores
from .backends import BackendError, connect_ray, run_local, run_ray, scenario_path
from .plan import PlannedRun, check_sweep, points
from .spec import SweepError, SweepSpec
from .tables import (EXPECTATIONS_FAILED, MEASURED, OK, WARNINGS, RunRow, choose, markdown_table, summarise,
                     write_results_csv)

_STATUS = {exit_codes.OK: OK, exit_codes.WARNINGS: WARNINGS, exit_codes.EXPECTATIONS_FAILED: EXPECTATIONS_FAILED,
           exit_codes.RUN_FAILED: "run_failed", exit_codes.INTERRUPTED: "interrupted", exit_codes.BAD_INPUT: "bad_input"}


def status_of(returncode: int | None) -> str:
    if returncode is None:
        return "not_run"
    return _STATUS.get(returncode, "crashed")


def finished(out: Path, run: PlannedRun) -> dict | None:
    """The metrics of a run whose folder is complete for this very scenario (metrics written,
    not interrupted, measured, and the same content hash of the resolved scenario), else None."""
    metrics = folder_metrics(out, run)
    if metrics is None or metrics.get("interrupted") or metrics.get("error"):
        return None
    return metrics


def interrupted_run(out: Path, run: PlannedRun) -> dict | None:
    """The metrics of a run whose folder is this very scenario's run, interrupted part way
    (metrics.json says so), else None: such a run is labelled `interrupted` and --resume runs
    it again."""
    metrics = folder_metrics(out, run)
    return metrics if metrics is not None and metrics.get("interrupted") else None


def folder_metrics(out: Path, run: PlannedRun) -> dict | None:
    """The metrics.json of the run's folder when that folder is a run of this very scenario
    (the same content hash of the resolved scenario), finished or not; else None.

    The run's scenario is resolved again under today's schema before it is hashed: a key added
    since, with its default, is what that run ran too, so it does not make hours of finished
    runs stale; a value that differs (a default that changed: the old one is written in the
    run's file) does."""
    folder = out / "runs" / run.run_id
    try:
        metrics = json.loads((folder / "metrics.json").read_text())
        resolved = dump_scenario(load_scenario(folder / "scenario.resolved.yaml"))
    except (OSError, ValueError, ScenarioError):
        return None
    if hashlib.sha256(resolved.encode()).hexdigest() != run.scenario_hash:
        return None
    return metrics


def run_sweep(sweep_file: Path, out: Path, workers: float | None = None, backend: str = "local",
              address: str | None = None, resume: bool = False, shared: bool = False, progress: bool = True,
              overrides: list[str] = (), stream=sys.stderr) -> int:
    """The `testbed sweep` command; returns its exit code."""
    try:
        spec, runs = check_sweep(sweep_file, overrides)
        _check_out(out, resume)
    except SweepError as exc:
        print(exc, file=stream)
        return exit_codes.BAD_INPUT
    pts = [p.params for p in points(spec, sweep_file)]
    varied = spec.varied()

    rows: dict[str, RunRow] = {}
    todo = []
    earlier = _earlier_rows(out) if resume else {}
    for r in runs:
        metrics = finished(out, r) if resume else None
        if metrics is not None:
            # The wall time its own sweep measured, as for every other row (metrics.json's
            # wall_time_s is the run's loop alone, without its start-up: another quantity).
            node, wall_s = earlier.get(r.run_id, ("", None))
            rows[r.run_id] = _row(spec, r, metrics, wall_s, exit_codes.of_run(metrics), node)
        else:
            rows[r.run_id] = RunRow(r.run_id, r.point.index, r.point.params, r.seed, "not_run", None, {})
            todo.append(r)

    from .._signals import interrupts_as_keyboard_interrupt
    session = None
    if backend == "ray" and todo:
        # Before anything is written: a sweep that cannot start (no Ray, a refused token) leaves
        # --out as it found it, so the same command, mended, is not refused as a second sweep.
        try:
            with interrupts_as_keyboard_interrupt():
                session = connect_ray(address, workers)
        except BackendError as exc:
            print(f"sweep: {exc}", file=stream)
            return exit_codes.RUN_FAILED
        except KeyboardInterrupt:
            print("sweep: interrupted while Ray started; no run started and nothing was written", file=stream)
            return exit_codes.INTERRUPTED
    try:
        out.mkdir(parents=True, exist_ok=True)
        _write_plan(out, sweep_file, runs)
        budget = float(workers) if workers else float(cores())
        print(f"sweep {sweep_file}: {len(runs)} runs ({len(pts)} points x {len(spec.seed_list())} seeds), "
              f"{len(runs) - len(todo)} already complete, {backend} backend"
              + (f", {budget:g} cores" if backend == "local" else f": {session.what}" if session else ""),
              file=stream, flush=True)

        from tqdm import tqdm
        bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", file=stream, disable=not progress,
                   dynamic_ncols=True)

        def done(r: PlannedRun, returncode: int | None, wall_s: float | None, log: str, where: str, stopped: bool,
                 lost: str | None = None) -> None:
            log_file = out / "logs" / f"{r.run_id}.log"
            if backend != "local":
                log_file.parent.mkdir(parents=True, exist_ok=True)
                log_file.write_text(log)
            try:
                metrics = json.loads((out / "runs" / r.run_id / "metrics.json").read_text())
            except (OSError, ValueError):
                metrics = {}
            # A run the backend lost (its Ray worker killed) started, unlike a `not_run`, and what
            # its folder holds, if anything, is no measurement.
            row = _row(spec, r, {} if lost else metrics, wall_s, returncode, where)
            if lost is not None:
                row.status = "crashed"
            elif stopped and row.status not in MEASURED:
                # However it ended (130 from its own handler, or a fatal error when Ctrl-C reached
                # it while Python was still starting), the sweep stopped it: --resume runs it again.
                row.status = "interrupted"
            if row.status not in MEASURED:
                tail = " | ".join(log.strip().splitlines()[-3:])
                row.error = f"{lost} (log {log_file})" if lost else f"exit {returncode} on {where}: {tail} (log {log_file})"
                bar.write(f"run {r.run_id} {row.status}: {row.error}", file=stream)
            rows[r.run_id] = row
            write_results_csv(out / "results.csv", list(rows.values()), varied)
            bar.update(1)

        interrupted = False
        t0 = time.perf_counter()
        try:
            with interrupts_as_keyboard_interrupt():
                if session is not None:
                    run_ray(todo, out, shared, done)
                elif todo:
                    run_local(todo, out, budget, done)
        except KeyboardInterrupt:
            interrupted = True
            _label_interrupted(out, spec, todo, rows, earlier)
        finally:
            bar.close()
        wall = time.perf_counter() - t0
        table = list(rows.values())
        _write_outputs(out, spec, sweep_file, table, pts, varied)
        counts = {s: sum(r.status == s for r in table) for s in dict.fromkeys(r.status for r in table)}
        print(f"{len(table)} runs in {wall:.1f} s: " + ", ".join(f"{n} {s}" for s, n in counts.items())
              + f"\nresults: {out / 'results.csv'}, {out / 'summary.json'}, {out / 'summary.png'}, {out / 'summary.md'}",
              file=stream)
        if interrupted:
            print("interrupted: finished runs are kept; continue with --resume", file=stream)
        return exit_codes.of_batch([r.exit_code for r in table], interrupted, expectations_fail=False)
    finally:
        if session is not None:
            session.close()


def _earlier_rows(out: Path) -> dict[str, tuple[str, float | None]]:
    """(where it ran, wall_s) of each run of an earlier sweep in `out`, from its results.csv."""
    import csv
    try:
        with open(out / "results.csv", newline="") as f:
            return {row["run_id"]: (row.get("node") or "", _seconds(row.get("wall_s"))) for row in csv.DictReader(f)}
    except (OSError, KeyError, csv.Error):
        return {}


def _seconds(cell: str | None) -> float | None:
    try:
        return float(cell) if cell else None
    except ValueError:
        return None


def _label_interrupted(out: Path, spec: SweepSpec, todo: list[PlannedRun], rows: dict[str, RunRow],
                       earlier: dict[str, tuple[str, float | None]]) -> None:
    """Rows still `not_run` whose folder says the run was interrupted (a backend that could not
    report it: a cancelled Ray task) become `interrupted`, with what that folder measured."""
    for r in todo:
        if rows[r.run_id].status != "not_run":
            continue
        metrics = interrupted_run(out, r)
        if metrics is not None:
            node, wall_s = earlier.get(r.run_id, ("", None))
            rows[r.run_id] = _row(spec, r, metrics, wall_s, exit_codes.of_run(metrics), node)


def _row(spec: SweepSpec, r: PlannedRun, metrics: dict, wall_s: float | None, exit_code: int | None, node: str) -> RunRow:
    return RunRow(r.run_id, r.point.index, r.point.params, r.seed, status_of(exit_code), wall_s,
                  choose(metrics, spec.metrics), node=node, exit_code=exit_code)


def _check_out(out: Path, resume: bool) -> None:
    """The output folder must be new, empty, or (with --resume) an earlier sweep's. An earlier
    sweep's folder is never cleared: its finished runs are what --resume keeps."""
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        if not (out / "plan.json").exists():
            raise SweepError(f"--out {out}: not empty and not a sweep folder (no plan.json); choose another --out")
        if not resume:
            raise SweepError(f"--out {out}: holds an earlier sweep; pass --resume to continue it "
                             "(finished runs of the same scenarios are kept), or choose another --out")


def _write_plan(out: Path, sweep_file: Path, runs: list[PlannedRun]) -> None:
    if Path(sweep_file).resolve() != (out / "sweep.yaml").resolve():
        shutil.copyfile(sweep_file, out / "sweep.yaml")
    for r in runs:
        f = scenario_path(out, r)
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(r.scenario_text)
    plan_rows = [{"run_id": r.run_id, "point": r.point.index, "params": r.point.params, "seed": r.seed,
                  "scenario": str(r.point.scenario), "scenario_hash": r.scenario_hash, "cores": r.cost} for r in runs]
    (out / "plan.json").write_text(json.dumps({"runs": plan_rows}, indent=1, default=str))


def _write_outputs(out: Path, spec: SweepSpec, sweep_file: Path, table: list[RunRow], pts: list[dict], varied: list[str]) -> None:
    from .figure import plot_summary

    write_results_csv(out / "results.csv", table, varied)
    summary = summarise(table, pts)
    names = list(dict.fromkeys(k for p in summary for k in p["metrics"]))
    shown = plot_summary(out / "summary.png", table, pts, names, Path(sweep_file).stem)
    # Chosen metrics are columns in the sweep file's order even where no run has a number yet
    # (time_to_satisfactory_s before any run got there): a table keeps its columns.
    chosen = list(dict.fromkeys(k for r in table if r.status in MEASURED for k in r.metrics))
    (out / "summary.md").write_text(markdown_table(summary, varied, chosen if spec.metrics else shown))
    (out / "summary.json").write_text(json.dumps({"sweep": str(sweep_file), "varied": varied,
                                                  "seeds": spec.seed_list(), "plotted": shown,
                                                  "points": summary}, indent=1, default=str))
