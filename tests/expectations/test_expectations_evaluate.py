"""The pure evaluation of expectations: every comparison, wildcard, list, window and skip rule."""

import numpy as np
import pytest

from testbed.expectations.evaluate import evaluate, format_outcomes, summary
from testbed.expectations.series import RunSeries
from testbed.scenario.schema import Expectation

METRICS = {
    "sim_time_s": 10.0, "interrupted": False, "error": None, "warnings": [],
    "contact_events": [{"t_s": 2.5, "a": "r0", "b": "o1", "kind": "robot-obstacle"}],
    "final_poses": {"r0": [1.0, 2.0, 0.5], "r1": [3.0, 4.0, 0.0]},
    "robots": {
        "r0": {"peak_speed_mps": 0.40, "contacts": [{"t_s": 2.5}], "min_distance_to_robot_m": 0.9,
               "min_distance_to_robot_at": {"other": "r1", "t_s": 7.25}, "agent": {"halt_reason_at_end": "none"}},
        "r1": {"peak_speed_mps": 0.30, "contacts": [], "min_distance_to_robot_m": 0.9,
               "min_distance_to_robot_at": {"other": "r0", "t_s": 7.25}, "agent": {"halt_reason_at_end": "mocap_stale"}},
    },
    "coverage": {"time_to_satisfactory_s": None},
}


def ex(metric, op, value, **kw):
    return Expectation(metric=metric, op=op, value=value, **kw)


def one(e, metrics=METRICS, series=None, end_s=None):
    [o] = evaluate([e], metrics, series, end_s)
    return o


@pytest.mark.parametrize("op,bound,passes", [
    ("<", 0.5, True), ("<", 0.4, False), ("<=", 0.4, True), ("<=", 0.39, False),
    (">", 0.39, True), (">", 0.4, False), (">=", 0.4, True), (">=", 0.41, False),
    ("==", 0.4, True), ("==", 0.41, False), ("!=", 0.41, True), ("!=", 0.4, False),
])
def test_every_comparison_on_a_number(op, bound, passes):
    o = one(ex("robots.r0.peak_speed_mps", op, bound))
    assert o.passed is passes and o.status == ("pass" if passes else "fail")
    assert o.measured == 0.4 and o.path == "robots.r0.peak_speed_mps"


def test_a_wildcard_needs_every_robot_and_names_the_one_that_failed():
    assert one(ex("robots.*.peak_speed_mps", "<", 0.5)).passed
    o = one(ex("robots.*.peak_speed_mps", "<", 0.35))
    assert not o.passed and o.path == "robots.r0.peak_speed_mps" and o.measured == 0.4
    # Passing, it shows the robot closest to the bound (the margin that was left).
    o = one(ex("robots.*.peak_speed_mps", ">", 0.1))
    assert o.passed and o.path == "robots.r1.peak_speed_mps"


def test_a_list_compares_by_its_length_and_an_event_list_says_when():
    o = one(ex("robots.*.contacts", "==", 0))
    assert not o.passed and o.path == "robots.r0.contacts" and o.measured == 1 and o.at_s == 2.5
    assert one(ex("contact_events", "<=", 1)).passed
    assert one(ex("warnings", "==", 0)).passed


@pytest.mark.parametrize("path", [
    "robots.r0.contacts", "robots.r1.contacts", "contact_events", "warnings", "final_poses.r0", "final_poses.r0.1",
    "robots.r0.peak_speed_mps", "interrupted", "error", "coverage.time_to_satisfactory_s",
    "robots.r1.agent.halt_reason_at_end",
])
def test_a_path_means_one_value_in_expect_in_the_python_api_and_in_a_sweep_table(path):
    # What `expect:` compares is what RunResult.metric returns and what a sweep tabulates: the
    # same number for a list (its length), the stored value for anything else.
    from pathlib import Path

    from testbed.api import RunResult
    from testbed.sweep.tables import choose
    measured = one(ex(path, "!=", "not a value any run has")).measured
    assert RunResult(Path("."), METRICS).metric(path) == measured
    assert choose(METRICS, [path])[path] == measured


def test_the_python_api_counts_a_list_as_expect_does_and_refuses_what_expect_cannot_name():
    from pathlib import Path

    from testbed.api import RunResult
    result = RunResult(Path("."), METRICS)
    assert result.metric("robots.r0.contacts") == 1 and result.metric("robots.r1.contacts") == 0
    assert result.metrics["robots"]["r0"]["contacts"] == [{"t_s": 2.5}], "the stored list is still there as it is"
    for path in ("robots.r0", "robots.r0.contacts.0.t_s"):
        assert one(ex(path, "==", 0)).why.startswith("the run's metrics.json has no such value")
        with pytest.raises(KeyError, match="not a value an expectation compares"):
            result.metric(path)
    with pytest.raises(KeyError, match=r"no 'peak_speed' in robots\.r0 \(did you mean peak_speed_mps\?\)"):
        result.metric("robots.r0.peak_speed")


def test_list_entries_by_index_and_the_time_of_a_closest_approach():
    assert one(ex("final_poses.r1.0", ">", 2.5)).passed
    assert not one(ex("final_poses.*.1", ">", 3.0)).passed
    o = one(ex("robots.r0.min_distance_to_robot_m", ">", 1.0))
    assert not o.passed and o.at_s == 7.25


def test_true_false_null_and_strings():
    assert one(ex("interrupted", "==", False)).passed
    assert not one(ex("interrupted", "==", True)).passed
    assert one(ex("interrupted", "!=", True)).passed
    assert one(ex("error", "==", None)).passed
    assert one(ex("coverage.time_to_satisfactory_s", "==", None)).passed
    assert not one(ex("coverage.time_to_satisfactory_s", "!=", None)).passed
    assert one(ex("robots.r1.agent.halt_reason_at_end", "==", "mocap_stale")).passed
    assert not one(ex("robots.*.agent.halt_reason_at_end", "==", "mocap_stale")).passed
    # A number is not a boolean (0 == False in Python, not here).
    assert not one(ex("robots.r1.contacts", "==", False)).passed


def test_a_missing_value_fails_it_does_not_pass():
    o = one(ex("coverage.time_to_satisfactory_s", "<=", 400))
    assert not o.passed and o.measured is None
    o = one(ex("tracking.final_error_m", "<", 0.1))
    assert not o.passed and "no such value" in o.why


def _series(t, v, name="series.coverage.error"):
    s = RunSeries({name})
    for ti, vi in zip(t, v):
        s.add(name, ti, vi)
    return s


T = np.round(np.arange(1, 1001) * 0.01, 2)        # 10 s at 100 Hz
E = np.exp(-T)                                  # falls below 0.01 at t = 4.61 s


def test_always_over_a_window():
    s = _series(T, E)
    o = one(ex("series.coverage.error", "<", 0.01, after_s=5.0), series=s)
    assert o.passed and o.at_s == 5.0 and o.measured == pytest.approx(np.exp(-5.0))
    o = one(ex("series.coverage.error", "<", 0.01, after_s=4.0), series=s)
    assert not o.passed and o.at_s == 4.0 and o.measured == pytest.approx(np.exp(-4.0))
    o = one(ex("series.coverage.error", "<", 0.5, before_s=0.5), series=s)
    assert not o.passed and o.at_s == 0.01  # the whole run from its first tick
    assert one(ex("series.coverage.error", "<", 0.5, after_s=1.0, before_s=2.0), series=s).passed
    assert not one(ex("series.coverage.error", "<", 0.3, after_s=1.0, before_s=2.0), series=s).passed


def test_eventually_passes_at_the_first_sample_that_meets_it():
    s = _series(T, E)
    o = one(ex("series.coverage.error", "<", 0.01, when="eventually", before_s=8.0), series=s)
    assert o.passed and o.at_s == 4.61
    o = one(ex("series.coverage.error", "<", 0.01, when="eventually", before_s=4.0), series=s)
    assert not o.passed and o.at_s == 4.0 and o.measured == pytest.approx(np.exp(-4.0))  # the closest it came
    # Without before_s the window closes with the run: never met is a failure, not a skip.
    o = one(ex("series.coverage.error", "<", 1e-6, when="eventually"), series=s)
    assert o.status == "fail" and o.at_s == 10.0


def test_a_window_the_run_did_not_reach_is_skipped_not_failed():
    s = _series(T, E)
    o = one(ex("series.coverage.error", "<", 0.001, after_s=400.0), series=s)
    assert o.status == "skip" and "before the window" in o.why
    # eventually: not met by the end, and the window was still open then
    o = one(ex("series.coverage.error", "<", 1e-6, when="eventually", before_s=489.9), series=s)
    assert o.status == "skip" and "489.9" in o.why
    # eventually in a window the run never reached: skipped too, with or without before_s
    assert one(ex("series.coverage.error", "<", 0.5, when="eventually", after_s=20.0), series=s).status == "skip"
    # ... but a window that closed inside the run fails
    assert one(ex("series.coverage.error", "<", 1e-6, when="eventually", before_s=9.0), series=s).status == "fail"
    # A skip never hides a failure: the part of an always-window the run covered counts.
    assert one(ex("series.coverage.error", "<", 0.01, after_s=3.0, before_s=400.0), series=s).status == "fail"


def test_series_wildcards_and_the_summary():
    s = RunSeries({"series.robots.r0.speed_mps", "series.robots.r1.speed_mps"})
    for t in T:
        s.add("series.robots.r0.speed_mps", t, 0.2)
        s.add("series.robots.r1.speed_mps", t, 0.6 if t == 7.0 else 0.2)
    o = one(ex("series.robots.*.speed_mps", "<", 0.5), series=s)
    assert not o.passed and o.path == "series.robots.r1.speed_mps" and o.at_s == 7.0 and o.measured == 0.6
    outcomes = evaluate([ex("series.robots.*.speed_mps", "<", 0.5), ex("sim_time_s", "==", 10.0),
                         ex("series.robots.*.speed_mps", "<", 0.5, after_s=100.0)], METRICS, s)
    sm = summary(outcomes)
    assert (sm["passed"], sm["failed"], sm["skipped"]) == (1, 1, 1)
    text = format_outcomes(sm)
    assert "expect[0] FAIL: series.robots.*.speed_mps < 0.5: measured 0.6 (series.robots.r1.speed_mps) at t = 7.00 s" in text
    assert text.endswith("expectations: 1 passed, 1 failed, 1 skipped")


def test_keeping_only_the_series_asked_for():
    s = RunSeries({"series.a"})
    s.add("series.b", 1.0, 2.0)
    assert s.names() == ["series.a"] and len(s("series.b")[0]) == 0


def test_an_interrupt_inside_a_sample_leaves_every_series_whole():
    # Ctrl-C raises KeyboardInterrupt wherever the run is: a sample is kept whole or not at all
    # (an interrupted run once had 219 times and 220 values, and its expectations crashed).
    class Interrupting:
        def __float__(self):
            raise KeyboardInterrupt

    s = RunSeries({"x"})
    s.add("x", 0.0, 1.0)
    with pytest.raises(KeyboardInterrupt):
        s.add("x", 0.01, Interrupting())
    t, v = s("x")
    assert t.tolist() == [0.0] and v.tolist() == [1.0]
