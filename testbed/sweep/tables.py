"""A sweep's tables: one row per run, and the spread over seeds at each point.

Pure functions of the runs' metrics; the files they become are written by `sweep.command`.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..expectations.evaluate import flatten_metrics, measured_value

# The statuses a run can end with; metrics are tabulated for the first two (a failed
# expectation is still a measurement).
OK, EXPECTATIONS_FAILED, WARNINGS = "ok", "expectations_failed", "ok_with_warnings"
MEASURED = (OK, WARNINGS, EXPECTATIONS_FAILED)


@dataclass
class RunRow:
    """One run's line in results.csv."""

    run_id: str
    point: int
    params: dict[str, Any]
    seed: int
    status: str                 # ok, ok_with_warnings, expectations_failed, run_failed, crashed, interrupted, not_run
    wall_s: float | None        # its `testbed run` process, start to exit [s]; None: never ran, or not known
    metrics: dict[str, Any]     # the chosen scalar metrics
    error: str = ""
    node: str = ""              # where it ran: "local", or the Ray node's address
    exit_code: int | None = None  # its `testbed run` exit code (None: never ran); status says it in words


def scalars(metrics: dict) -> dict[str, float | int | bool | str | None]:
    """Every scalar of a metrics.json, by dotted path (lists are left out, their numeric entries kept)."""
    return {k: v for k, v in flatten_metrics(metrics).items() if not isinstance(v, (list, dict))}


def choose(metrics: dict, wanted: list[str] | None) -> dict[str, Any]:
    """The metrics a sweep tabulates: `wanted` paths (`*` one segment) or every scalar. A wanted
    path this run does not have is there as None (a cell left empty), not an error: a metric
    such as time_to_satisfactory_s is absent when the run never got there."""
    if wanted is None:
        return scalars(metrics)
    # A list named on its own is tabulated by its length, as an expectation compares it.
    flat = {k: measured_value(v) for k, v in flatten_metrics(metrics).items() if not isinstance(v, dict)}
    out = {}
    for pattern in wanted:
        if "*" not in pattern:
            out[pattern] = flat.get(pattern)
            continue
        rx = re.compile("^" + re.escape(pattern).replace(r"\*", r"[^.]+") + "$")
        out.update({k: v for k, v in flat.items() if rx.match(k)})
    return out


def write_results_csv(path: Path, rows: list[RunRow], varied: list[str]) -> None:
    """results.csv: run id, point, the varied parameters, seed, status, wall_s (RunRow.wall_s:
    the same quantity for a run kept by --resume as for one run now), where it ran, the metrics,
    the error (if any)."""
    metric_cols = list(dict.fromkeys(k for r in rows for k in r.metrics))
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run_id", "point", *varied, "seed", "status", "wall_s", "node", *metric_cols, "error"])
        for r in rows:
            w.writerow([r.run_id, r.point, *(_cell(r.params.get(p)) for p in varied), r.seed, r.status,
                        "" if r.wall_s is None else f"{r.wall_s:.3f}", r.node, *(_cell(r.metrics.get(k)) for k in metric_cols),
                        r.error])


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def spread(values: list[float]) -> dict[str, float | int]:
    """mean, sample standard deviation (0 for one value), min, max and count of finite values."""
    xs = [float(v) for v in values if _number(v) and math.isfinite(float(v))]
    n = len(xs)
    if n == 0:
        return {"count": 0}
    mean = sum(xs) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1)) if n > 1 else 0.0
    return {"mean": mean, "sd": sd, "min": min(xs), "max": max(xs), "count": n}


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def summarise(rows: list[RunRow], points: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per point: its parameters, how many runs it has and how many were measured, and the
    spread over seeds of every numeric metric (a metric absent from a run is counted out,
    and the count says so)."""
    out = []
    for i, params in enumerate(points):
        mine = [r for r in rows if r.point == i]
        measured = [r for r in mine if r.status in MEASURED]
        names = list(dict.fromkeys(k for r in measured for k, v in r.metrics.items() if _number(v)))
        out.append({"point": i, "params": params, "runs": len(mine), "measured": len(measured),
                    "seeds": [r.seed for r in measured],
                    "metrics": {k: spread([r.metrics.get(k) for r in measured]) for k in names}})
    return out


def markdown_table(points: list[dict[str, Any]], varied: list[str], metrics: list[str], digits: int = 3) -> str:
    """The summary as a Markdown table: a row per point, its parameters, how many runs were
    measured, and each metric's mean ± sd over seeds with its range."""
    head = [*varied, "runs", *metrics]
    lines = ["| " + " | ".join(f"`{h}`" if h in metrics or h in varied else h for h in head) + " |",
             "|" + " --- |" * len(head)]
    for p in points:
        cells = [_param(p["params"].get(v)) for v in varied] + [f"{p['measured']}/{p['runs']}"]
        for m in metrics:
            s = p["metrics"].get(m, {"count": 0})
            cells.append("–" if not s["count"] else
                         f"{s['mean']:.{digits}g} ± {s['sd']:.2g} ({s['min']:.{digits}g}–{s['max']:.{digits}g})"
                         + ("" if s["count"] == p["measured"] else f", n={s['count']}"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _param(v: Any) -> str:
    return "" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v)
