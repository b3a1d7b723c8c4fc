"""The README's results tables are what their commands print: each table's short version, run
now, prints what it printed when the table was made (tools/readme_tables.py)."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "tools" / "readme_tables.py")
readme_tables = sys.modules["readme_tables"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(readme_tables)


def test_every_results_table_has_its_block_and_prints_its_command():
    text = readme_tables.README.read_text()
    blocks = readme_tables.readme_blocks(text)
    assert set(blocks) == set(readme_tables.TABLES)
    for name, t in readme_tables.TABLES.items():
        for c in t.commands:
            assert c in text, name
        assert blocks[name].startswith("| "), f"{name}: the block holds no table"


@pytest.mark.long
@pytest.mark.parametrize("name", sorted(readme_tables.TABLES))
def test_a_table_is_what_its_command_prints_on_a_short_run(name):
    assert readme_tables.check([name]) == []


def test_a_stale_table_is_caught(tmp_path, monkeypatch):
    # The check compares against the kept short version: one that differs is a problem, named.
    t = readme_tables.TABLES["tracking_closing"]
    monkeypatch.setattr(readme_tables, "SNAPSHOTS", tmp_path)
    (tmp_path / "tracking_closing.md").write_text("| sensor | 0 s |\n| --- | --- |\n| bearing only | 99 m |\n")
    monkeypatch.setitem(readme_tables.TABLES, "tracking_closing",
                        readme_tables.Table(t.name, t.commands, lambda d: "| sensor | 0 s |\n| --- | --- |\n| bearing only | 20 m |\n",
                                            t.render))
    problems = readme_tables.check(["tracking_closing"])
    assert any("the README table is stale" in p and "99 m" in p and "20 m" in p for p in problems), problems
    assert any("columns are not the command's" in p for p in problems), problems


def test_tables_compare_their_text_exactly_and_their_figures_within_the_tolerance():
    same = readme_tables.same_table
    a = "| gsr | 20/20 | 0.0299 ± 0.0053 (0.0223–0.0413) |\n"
    assert same(a, a)
    assert same(a, a.replace("0.0299", "0.0300"))           # 0.3 %: another CPU's last bits
    assert not same(a, a.replace("0.0299", "0.0320"))       # 7 %: the code changed what it measures
    assert not same(a, a.replace("gsr", "rm"))
    assert not same(a, a.replace("20/20", "19/20"))


def test_two_sweeps_stand_in_one_table_a_row_per_scenario_and_law(tmp_path):
    # The escape's table: each sweep's runs, read from their metrics.json, side by side per scenario.
    def sweep(name, rows):
        out = tmp_path / name
        lines = ["run_id,point,scenario,seed,status,wall_s,node,error"]
        for rid, scenario, seed, status, err in rows:
            lines.append(f"{rid},0,{scenario},{seed},{status},1.0,local,")
            if err is not None:
                (out / "runs" / rid).mkdir(parents=True)
                (out / "runs" / rid / "metrics.json").write_text(
                    '{"coverage": {"final_coverage_error": %r}, "contact_events": [], "robots": {"r1": {"x": 1}}}' % err)
        (out / "results.csv").write_text("\n".join(lines) + "\n")
        return out
    a = sweep("a", [("exp1-s1", "exp1", 1, "ok", 0.2), ("exp1-s2", "exp1", 2, "ok", 0.4), ("exp2-s1", "exp2", 1, "ok", 0.3)])
    b = sweep("b", [("exp1-s1", "exp1", 1, "ok", 0.01), ("exp1-s2", "exp1", 2, "run_failed", None)])
    md = readme_tables._laws_md([("A", a), ("B", b)], ["coverage.final_coverage_error", "contact_events"], ["exp1", "exp2"])
    lines = md.splitlines()
    assert lines[0] == "| `scenario` | `law` | runs | `coverage.final_coverage_error` | `contact_events` |"
    assert lines[2].startswith("| exp1 | A | 2/2 | 0.3 ± 0.14 (0.2–0.4) | 0 ± 0")
    assert lines[3].startswith("| exp1 | B | 1/2 | 0.01 ± 0 (0.01–0.01) |")  # the failed run counted out
    assert lines[4].startswith("| exp2 | A | 1/1 |")
    assert len(lines) == 5                                                    # no exp2 row for B: it has none
