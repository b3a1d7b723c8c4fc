"""What every kind of run writes at its end, in-process or the full stack's simulator, finished,
interrupted or failed: metrics.json with the run's warnings and its expectations' outcomes, and
series.npz. Below both runners, so that neither imports the other for it."""

from __future__ import annotations

import json
from pathlib import Path

from .expectations.series import RunSeries
from .scenario import Scenario


def write_metrics(out: Path, result: dict, scn: Scenario, series: RunSeries | None = None) -> None:
    """Add the run's warnings and the outcome of its expectations to its metrics and write
    metrics.json, and series.npz when expectations kept series (every kind of run, also an
    interrupted or failed one, ends here)."""
    from .run_warnings import run_warnings
    from .scenario.checks import advisories
    result["warnings"] = run_warnings(result, advisories(scn))
    if scn.expect:
        from .expectations.evaluate import evaluate, summary
        result["expectations"] = summary(evaluate(scn.expect, result, series))
    if series is not None and series.wanted:
        series.save(Path(out) / "series.npz")
    (Path(out) / "metrics.json").write_text(json.dumps(result, indent=2))
