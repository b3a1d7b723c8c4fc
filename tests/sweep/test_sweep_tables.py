"""A sweep's tables, from hand-made rows: the spread over seeds and what a row holds."""

import csv
import math

from testbed.sweep.tables import RunRow, choose, spread, summarise, write_results_csv


def test_spread_is_the_sample_statistics_of_the_finite_values():
    s = spread([1.0, 2.0, 4.0, None, float("nan"), True])
    assert s["count"] == 3 and s["mean"] == 7 / 3 and s["min"] == 1.0 and s["max"] == 4.0
    assert math.isclose(s["sd"], math.sqrt(((1 - 7 / 3) ** 2 + (2 - 7 / 3) ** 2 + (4 - 7 / 3) ** 2) / 2))
    assert spread([5])["sd"] == 0.0
    assert spread([None]) == {"count": 0}


def test_choose_takes_paths_wildcards_and_list_lengths():
    m = {"coverage": {"final_coverage_error": 0.1, "time_to_satisfactory_s": None},
         "robots": {"r1": {"contacts": [1, 2], "x": 1.0}, "r2": {"contacts": [], "x": 2.0}},
         "final_poses": {"r1": [1.0, 2.0, 0.0]}}
    assert choose(m, ["coverage.final_coverage_error", "robots.*.contacts", "coverage.missing"]) == {
        "coverage.final_coverage_error": 0.1, "robots.r1.contacts": 2, "robots.r2.contacts": 0, "coverage.missing": None}
    every = choose(m, None)
    assert every["robots.r1.x"] == 1.0 and every["final_poses.r1.1"] == 2.0
    assert "robots.r1.contacts" not in every and "final_poses.r1" not in every  # lists only by name


def test_summary_counts_only_measured_runs_and_says_how_many():
    rows = [RunRow("a", 0, {"g": 1}, 1, "ok", 1.0, {"e": 1.0, "t": None}),
            RunRow("b", 0, {"g": 1}, 2, "expectations_failed", 1.0, {"e": 3.0, "t": 5.0}),
            RunRow("c", 0, {"g": 1}, 3, "run_failed", 1.0, {}, "boom"),
            RunRow("d", 1, {"g": 2}, 1, "ok", 1.0, {"e": 0.5})]
    s = summarise(rows, [{"g": 1}, {"g": 2}])
    assert s[0]["runs"] == 3 and s[0]["measured"] == 2 and s[0]["seeds"] == [1, 2]
    assert s[0]["metrics"]["e"]["mean"] == 2.0 and s[0]["metrics"]["t"]["count"] == 1
    assert s[1]["metrics"]["e"] == {"mean": 0.5, "sd": 0.0, "min": 0.5, "max": 0.5, "count": 1}


def test_results_csv_has_a_row_per_run_and_a_column_per_metric(tmp_path):
    rows = [RunRow("a", 0, {"g": 1.5}, 1, "ok", 1.25, {"e": 0.1}),
            RunRow("b", 1, {"g": 2.5}, 1, "run_failed", None, {}, "exit 3")]
    write_results_csv(tmp_path / "r.csv", rows, ["g"])
    got = list(csv.DictReader(open(tmp_path / "r.csv")))
    assert got[0] == {"run_id": "a", "point": "0", "g": "1.5", "seed": "1", "status": "ok", "wall_s": "1.250", "node": "",
                      "e": "0.1", "error": ""}
    assert got[1]["e"] == "" and got[1]["error"] == "exit 3" and got[1]["wall_s"] == ""


def test_the_markdown_table_has_a_row_per_point_with_mean_sd_and_range():
    rows = [RunRow("a", 0, {"g": 1.5}, 1, "ok", 1.0, {"e": 1.0}), RunRow("b", 0, {"g": 1.5}, 2, "ok", 1.0, {"e": 3.0}),
            RunRow("c", 1, {"g": 2.5}, 1, "run_failed", 1.0, {})]
    from testbed.sweep.tables import markdown_table
    text = markdown_table(summarise(rows, [{"g": 1.5}, {"g": 2.5}]), ["g"], ["e"])
    lines = text.splitlines()
    assert lines[0] == "| `g` | runs | `e` |"
    assert lines[2] == "| 1.5 | 2/2 | 2 ± 1.4 (1–3) |"
    assert lines[3] == "| 2.5 | 0/1 | – |"
