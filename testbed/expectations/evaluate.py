"""Evaluate a scenario's expectations on a finished run (pure: metrics and series in, outcomes out).

A metric (``robots.*.contacts == 0``) is compared once per path the pattern selects; a list
compares by its length; the expectation passes when every selected path passes. A time series
(``series.coverage.error < 0.001`` with ``after_s: 400``) is compared sample by sample inside
its window: ``when: always`` fails at the first sample that breaks it, ``when: eventually``
passes at the first that meets it.

A window the run did not reach cannot be judged: a short run (``--duration 10``) of a scenario
that expects something after 400 s *skips* that expectation instead of failing it, so CI can run
short versions of long scenarios and still check everything the short version covers.
``eventually`` is skipped likewise while its window had not closed when the run ended (a window
without ``before_s`` closes with the run: not met by then is a failure).
"""

from __future__ import annotations

import math
import operator
from dataclasses import asdict, dataclass

from .catalogue import matches

PASS, FAIL, SKIP = "pass", "fail", "skip"
_OPS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge, "==": operator.eq, "!=": operator.ne}


@dataclass(frozen=True)
class Outcome:
    """One expectation's result. ``path`` is the selected path that decided it (the first that
    failed, else the one closest to failing); ``at_s`` where in the recording to look."""

    index: int
    metric: str
    op: str
    value: object
    status: str
    measured: object = None
    path: str | None = None
    at_s: float | None = None
    why: str = ""
    message: str = ""

    @property
    def passed(self) -> bool:
        return self.status == PASS

    def as_dict(self) -> dict:
        return asdict(self)

    def line(self) -> str:
        """One line a person reads: status, the check, what was measured and where."""
        check = f"{self.metric} {self.op} {_fmt(self.value)}"
        got = "not judged" if self.status == SKIP else f"measured {_fmt(self.measured)}"
        got += f" ({self.path})" if self.path and self.path != self.metric else ""
        at = f" at t = {self.at_s:.2f} s" if self.at_s is not None else ""
        why = f"; {self.why}" if self.why else ""
        msg = f" - {self.message}" if self.message else ""
        return f"expect[{self.index}] {self.status.upper()}: {check}: {got}{at}{why}{msg}"


def evaluate(expectations, metrics: dict, series=None, end_s: float | None = None) -> list[Outcome]:
    """Outcomes of `expectations` (schema ``Expectation`` objects) on a run's `metrics`.

    series: a callable name -> (t, values) for the run's kept time series; end_s: the sim time
    the run reached (default metrics["sim_time_s"]).
    """
    end = metrics.get("sim_time_s", 0.0) if end_s is None else end_s
    flat = flatten_metrics(metrics)
    out = []
    for i, e in enumerate(expectations):
        if e.metric.startswith("series."):
            out.append(_series(i, e, series, end))
        else:
            out.append(_metric(i, e, flat, metrics))
    return out


def summary(outcomes: list[Outcome]) -> dict:
    """What metrics.json keeps: the counts and every outcome."""
    return {"passed": sum(o.status == PASS for o in outcomes), "failed": sum(o.status == FAIL for o in outcomes),
            "skipped": sum(o.status == SKIP for o in outcomes), "results": [o.as_dict() for o in outcomes]}


def format_outcomes(summary_: dict) -> str:
    """The block printed at the end of a run: one line per expectation, then the counts."""
    lines = [Outcome(**r).line() for r in summary_["results"]]
    lines.append(f"expectations: {summary_['passed']} passed, {summary_['failed']} failed, {summary_['skipped']} skipped")
    return "\n".join(lines)


def _metric(i, e, flat: dict, metrics: dict) -> Outcome:
    paths = matches(e.metric, flat)
    base = dict(index=i, metric=e.metric, op=e.op, value=e.value, message=e.message)
    if not paths:
        return Outcome(**base, status=FAIL, why="the run's metrics.json has no such value (the run ended early or "
                                                 "produced no estimate)")
    results = [(p, measured_value(flat[p])) for p in paths]
    failed = [(p, m) for p, m in results if not _holds(m, e.op, e.value)]
    p, m = failed[0] if failed else _closest(results, e.op)
    return Outcome(**base, status=FAIL if failed else PASS, measured=m, path=p, at_s=_time_of(p, flat))


def _series(i, e, series, end: float) -> Outcome:
    base = dict(index=i, metric=e.metric, op=e.op, value=e.value, message=e.message)
    names = matches(e.metric, series.names()) if series is not None else []
    if not names:
        return Outcome(**base, status=FAIL, why="the run kept no such series")
    lo = -math.inf if e.after_s is None else e.after_s
    hi = math.inf if e.before_s is None else e.before_s
    outcomes = []
    for name in names:
        t, v = series(name)
        inside = (t >= lo) & (t <= hi)
        tw, vw = t[inside], v[inside]
        ok = _OPS[e.op](vw, e.value)
        if e.when == "always":
            if not len(tw):
                outcomes.append((SKIP, name, None, None, f"the run ended at {end:g} s, before the window"))
            elif not ok.all():
                k = int(ok.argmin())
                outcomes.append((FAIL, name, float(vw[k]), float(tw[k]), "first sample that breaks it"))
            else:
                k = _worst_index(vw, e.op)
                outcomes.append((PASS, name, float(vw[k]), float(tw[k]), "closest sample to the bound"))
        else:
            if ok.any():
                k = int(ok.argmax())
                outcomes.append((PASS, name, float(vw[k]), float(tw[k]), "first sample that meets it"))
            elif end < lo:
                outcomes.append((SKIP, name, None, None, f"the run ended at {end:g} s, before the window"))
            elif e.before_s is not None and end < e.before_s:
                outcomes.append((SKIP, name, None, None, f"not met when the run ended at {end:g} s, before the "
                                                         f"window closes at {hi:g} s"))
            else:
                k = _worst_index(vw, e.op, best=True) if len(vw) else None
                outcomes.append((FAIL, name, None if k is None else float(vw[k]), None if k is None else float(tw[k]),
                                 "never met in the window (the closest sample)" if k is not None else "no sample in the window"))
    for status in (FAIL, SKIP, PASS):
        hit = [o for o in outcomes if o[0] == status]
        if hit:
            s, name, m, at, why = hit[0]
            return Outcome(**base, status=s, measured=m, path=name, at_s=at, why=why)
    raise AssertionError("unreachable")


def measured_value(v):
    """What a metric path stands for wherever it is compared or shown (an expectation,
    RunResult.metric, a sweep's table): a list by its length (contact events, warnings: how
    many), any other value as stored."""
    return len(v) if isinstance(v, list) else v


def _holds(measured, op: str, bound) -> bool:
    if isinstance(bound, bool) or isinstance(measured, bool):
        same = isinstance(measured, bool) and isinstance(bound, bool) and measured == bound
        return same if op == "==" else not same
    if bound is None or isinstance(bound, str) or measured is None or isinstance(measured, str):
        return _OPS[op](measured, bound) if op in ("==", "!=") else False
    return bool(_OPS[op](float(measured), float(bound)))


def _closest(results, op):
    """The passing (path, value) nearest to failing, to show how much margin there was."""
    nums = [(p, m) for p, m in results if isinstance(m, (int, float)) and not isinstance(m, bool)]
    if not nums or op in ("==", "!="):
        return results[0]
    return (max if op in ("<", "<=") else min)(nums, key=lambda pm: pm[1])


def _worst_index(v, op, best: bool = False) -> int:
    upper = op in ("<", "<=")
    if op in ("==", "!="):
        return 0
    return int(v.argmin() if upper == best else v.argmax())


def _time_of(path: str, flat: dict) -> float | None:
    """When a whole-run figure happened, where metrics.json says: the `<name>_at.t_s` beside a
    closest approach, the first entry's `t_s` of an event list."""
    head, _, leaf = path.rpartition(".")
    at = f"{head}.{leaf.removesuffix('_m')}_at.t_s" if head else f"{leaf.removesuffix('_m')}_at.t_s"
    if isinstance(flat.get(at), (int, float)):
        return float(flat[at])
    v = flat.get(path)
    if isinstance(v, list) and v and isinstance(v[0], dict) and "t_s" in v[0]:
        return float(v[0]["t_s"])
    return None


def flatten_metrics(d, prefix: str = "") -> dict:
    """{dotted path: value} of every value; a list both whole and, when it is a vector of
    numbers, entry by entry."""
    out = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(flatten_metrics(v, f"{prefix}{k}."))
    elif isinstance(d, list):
        out[prefix[:-1]] = d
        for k, v in enumerate(d):
            if isinstance(v, (int, float)) and not isinstance(v, bool):  # a vector: poses, sigmas
                out[f"{prefix}{k}"] = v
    else:
        out[prefix[:-1]] = d
    return out


def _fmt(v) -> str:
    if isinstance(v, bool) or v is None:
        return {True: "true", False: "false", None: "null"}[v]
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)
