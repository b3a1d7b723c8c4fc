"""The documentation's results tables are what their commands print: each table's short version, run
now, prints what it printed when the table was made (tools/doc_tables.py)."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("doc_tables", ROOT / "tools" / "doc_tables.py")
doc_tables = sys.modules["doc_tables"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(doc_tables)


def test_every_results_table_has_its_block_and_prints_its_command():
    blocks = doc_tables.page_blocks()
    assert set(blocks) == set(doc_tables.TABLES)
    for name, t in doc_tables.TABLES.items():
        page, block = blocks[name]
        for c in t.commands:
            assert c in page.read_text(), name
        assert block.startswith("| "), f"{name}: the block holds no table"


@pytest.mark.long
@pytest.mark.parametrize("name", sorted(doc_tables.TABLES))
def test_a_table_is_what_its_command_prints_on_a_short_run(name):
    assert doc_tables.check([name]) == []


def test_a_stale_table_is_caught(tmp_path, monkeypatch):
    # The check compares against the kept short version: one that differs is a problem, named.
    t = doc_tables.TABLES["tracking_closing"]
    monkeypatch.setattr(doc_tables, "SNAPSHOTS", tmp_path)
    (tmp_path / "tracking_closing.md").write_text("| sensor | 0 s |\n| --- | --- |\n| bearing only | 99 m |\n")
    monkeypatch.setitem(doc_tables.TABLES, "tracking_closing",
                        doc_tables.Table(t.name, t.commands, lambda d: "| sensor | 0 s |\n| --- | --- |\n| bearing only | 20 m |\n",
                                            t.render))
    problems = doc_tables.check(["tracking_closing"])
    assert any("the table is stale" in p and "99 m" in p and "20 m" in p for p in problems), problems
    assert any("columns are not the command's" in p for p in problems), problems


def test_tables_compare_their_text_exactly_and_their_figures_within_the_tolerance():
    same = doc_tables.same_table
    a = "| gsr | 20/20 | 0.0299 ± 0.0053 (0.0223–0.0413) |\n"
    assert same(a, a)
    assert same(a, a.replace("0.0299", "0.0300"))           # 0.3 %: another CPU's last bits
    assert not same(a, a.replace("0.0299", "0.0320"))       # 7 %: the code changed what it measures
    assert not same(a, a.replace("gsr", "rm"))
    assert not same(a, a.replace("20/20", "19/20"))


def _sweep_folder(out, runs):
    """A sweep's output folder as the sweep writes it: results.csv, and metrics.json (plus
    scenario.resolved.yaml where given) for each run that has metrics. `runs`: (scenario, seed,
    metrics or None for a failed run, resolved scenario text or None)."""
    lines = ["run_id,point,scenario,seed,status,wall_s,node,error"]
    for scenario, seed, metrics, resolved in runs:
        rid = f"{scenario}-s{seed}"
        lines.append(f"{rid},0,{scenario},{seed},{'ok' if metrics is not None else 'run_failed'},1.0,local,")
        if metrics is not None:
            (out / "runs" / rid).mkdir(parents=True)
            (out / "runs" / rid / "metrics.json").write_text(json.dumps(metrics))
            if resolved is not None:
                (out / "runs" / rid / "scenario.resolved.yaml").write_text(resolved)
    (out / "results.csv").write_text("\n".join(lines) + "\n")
    return out


def _err(e):
    return None if e is None else {"coverage": {"final_coverage_error": e}, "contact_events": [], "robots": {"r1": {"x": 1}}}


def test_two_sweeps_stand_in_one_table_a_row_per_scenario_and_law(tmp_path):
    # The escape's table: each sweep's runs, read from their metrics.json, side by side per scenario.
    a = _sweep_folder(tmp_path / "a", [("exp1", 1, _err(0.2), None), ("exp1", 2, _err(0.4), None), ("exp2", 1, _err(0.3), None)])
    b = _sweep_folder(tmp_path / "b", [("exp1", 1, _err(0.01), None), ("exp1", 2, None, None)])
    md = doc_tables._laws_md([("A", a), ("B", b)], ["coverage.final_coverage_error", "contact_events"], ["exp1", "exp2"])
    lines = md.splitlines()
    assert lines[0] == "| `scenario` | `law` | runs | `coverage.final_coverage_error` | `contact_events` |"
    assert lines[2].startswith("| exp1 | A | 2/2 | 0.3 ± 0.14 (0.2–0.4) | 0 ± 0")
    assert lines[3].startswith("| exp1 | B | 1/2 | 0.01 ± 0 (0.01–0.01) |")  # the failed run counted out
    assert lines[4].startswith("| exp2 | A | 1/1 |")
    assert len(lines) == 5                                                    # no exp2 row for B: it has none


def test_a_paired_table_compares_the_seeds_both_sweeps_measured(tmp_path):
    # other - base per seed, over the seeds both have; a failed run is no pair.
    def sweep(name, errs):
        return _sweep_folder(tmp_path / name, [("exp1", seed, _err(e), None) for seed, e in errs.items()])
    base = sweep("base", {1: 0.30, 2: 0.20, 3: 0.40, 4: 0.25})
    other = sweep("other", {1: 0.10, 2: 0.25, 3: 0.38, 4: None, 5: 0.01})
    md = doc_tables._paired_md(("thesis", base), ("escape", other), "coverage.final_coverage_error", ["exp1", "exp2"])
    lines = md.splitlines()
    assert lines[0].startswith("| `scenario` | seeds in both | escape lower | mean escape - thesis |")
    # seeds 1-3: -0.2, +0.05, -0.02 -> lower on 2, mean -0.0567, drop -0.2 (1), rise 0.05 (2)
    assert lines[2] == "| exp1 | 3 | 2 | -0.0567 | -0.2 (1) | 0.05 (2) |"
    assert len(lines) == 3  # no exp2 runs: no row


def test_the_performance_table_is_the_benchmarks_figures(tmp_path):
    # Every cell comes from the two benchmarks' JSON; a case a benchmark did not run is blank.
    physics = {"date": "2026-01-02", "machine": "x86_64, CPU", "python": "3.11", "pybullet_api": 1, "cpus": 2,
               "load_average_1min": 0.1,
               "results": [{"robots": 3, "physics_hz": 1000, "simulator": {"sim_s_per_wall_s": 4.7}, "ratio": {"wall": 0.52}},
                           {"robots": 3, "physics_hz": 240, "simulator": {"sim_s_per_wall_s": 9.0}, "ratio": {"wall": 0.9}}]}
    runtime = {"cpus": 2, "load_average_1min": 0.2,
               "results": [{"robots": 3, "ratio": 0.42, "full_stack_rtf": 1.5, "bare_physics_rtf": 3.58,
                            "inprocess_ratio": 0.37, "inprocess_rtf": 1.32, "cpu_s_per_sim_s": 1.41,
                            "inprocess_cpu_s_per_sim_s": 0.76, "startup_s": 2.1, "inprocess_startup_s": 0.15,
                            "deadline_misses": 0}],
               "fresh_command": [{"robots": 3, "transport": "udp", "startup_s": 1.6, "command_s": 4.2},
                                 {"robots": 3, "transport": "inprocess", "startup_s": 0.9, "command_s": 2.5}],
               "many_robots": [{"robots": 40, "transport": "udp", "started": False, "error": "r7 did not say HELLO",
                                "deadline_misses": None},
                               {"robots": 40, "transport": "inprocess", "started": True, "ratio": 0.59,
                                "full_stack_rtf": 0.24, "bare_physics_rtf": 0.4, "cpu_s_per_sim_s": 4.4,
                                "startup_s": 0.38, "deadline_misses": 0, "error": None}]}
    (tmp_path / "p.json").write_text(json.dumps(physics))
    (tmp_path / "r.json").write_text(json.dumps(runtime))
    lines = doc_tables._performance_md(tmp_path / "p.json", tmp_path / "r.json").splitlines()
    assert lines[0] == "| measure | 3 robots | 40 robots |"
    assert lines[2] == "| simulator / PyBullet stepping alone, 1 kHz (simulator speed) | 0.52 (4.70x real time) |  |"
    assert lines[3] == "| full stack (UDP, lockstep, recording on) / simulator | 0.42 (1.50x vs 3.58x) | did not start (r7 did not say HELLO) |"
    assert lines[4] == "| in-process / simulator | 0.37 (1.32x) | 0.59 (0.24x) |"
    assert lines[5].endswith("| 1.41 / 0.76 |  |")  # no UDP figure for 40: no pair
    assert lines[6] == "| start-up to the first tick, UDP / in-process (in the benchmark's process, its imports done) | 2.1 s / 0.15 s |  |"
    assert lines[7] == "| a fresh `testbed run` of 1 s: start-up to the first tick, whole command, UDP / in-process | 1.6 s, 4.2 s / 0.9 s, 2.5 s |  |"
    assert lines[-1].startswith("Measured 2026-01-02 on x86_64, CPU, 2 CPUs")


def test_first_contacts_are_told_before_and_after_the_link_cut(tmp_path):
    cut = "mocap: {link_faults: [{robot: r2, start_s: %s}]}\n"
    out = _sweep_folder(tmp_path / "s", [
        ("exp5", 1, {"contact_events": []}, cut % 400.0),
        ("exp5", 2, {"contact_events": [{"t_s": 35.7}, {"t_s": 90.0}]}, cut % 400.0),
        ("exp5", 3, {"contact_events": [{"t_s": 413.8}]}, cut % 400.0),
        ("exp5", 4, {"contact_events": [{"t_s": 420.0}]}, cut % 450.0),  # before its own, later cut
        ("exp5", 5, None, None)])                                          # failed: not counted
    md = doc_tables._first_contacts_md([("thesis", out)], "exp5").splitlines()
    assert md[2] == "| thesis | 4 | 2 | 1: –, 2: 35.7, 3: 413.8, 4: 420.0 (400, 450) |"
