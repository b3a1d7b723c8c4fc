"""The documentation's results tables, generated from the commands that measure them, and their check.

Each results table (in README.md or a page under docs/) sits between ``<!-- table: NAME -->`` and ``<!-- /table -->``,
and NAME is an entry of TABLES: the command that measures it at full length (minutes to hours),
the file that command writes and how it becomes Markdown, and a short version of the same
command (seconds). The short version's Markdown, made by the same code as the table, is kept in
tests/doc_tables/NAME.md, so a change that alters what the command prints shows as a short
version that no longer matches: the table is stale, and is measured and written again. A table
of timings has no short version (a busy machine moves them): it is only written.

    python tools/doc_tables.py write NAME --from DIR [DIR ...]   # the full commands' output folders (or files)
    python tools/doc_tables.py check [NAME ...]        # exit 1 if a short version or a page's block differs

Runs are lockstep, so a short version prints the same figures on every run of the same code on
one machine (the sweeps' short versions run in-process: bit-identical to UDP, and immune to a
busy machine); figures are compared within REL_TOL, for another machine's last bits.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_pages import pages  # noqa: E402  (a sibling module of these tools)
from typing import Callable

import yaml

from testbed.sweep.tables import MEASURED, RunRow, choose, markdown_table, summarise

ROOT = Path(__file__).resolve().parents[1]
SNAPSHOTS = ROOT / "tests" / "doc_tables"


@dataclass(frozen=True)
class Table:
    name: str
    commands: tuple[str, ...]                 # the full measurement, as its page prints it (one output folder each)
    short: Callable[[Path], str] | None       # run the short version into a folder, return its Markdown (None: timings, no short version)
    render: Callable[..., str]                # Markdown from the full commands' output folders, in `commands`' order


def _sweep_short(sweep: str, seeds: list[int], duration_s: float, scenarios: list[str] | None = None) -> Callable[[Path], str]:
    """The sweep on `seeds` for `duration_s` of sim time, in-process; `scenarios` (names) keeps
    those of a multi-scenario sweep."""
    run = _sweep_run(sweep, seeds, duration_s, scenarios)
    return lambda work: _sweep_md(run(work))


def _sweep_run(sweep: str, seeds: list[int], duration_s: float, scenarios: list[str] | None = None) -> Callable[[Path], Path]:
    """:func:`_sweep_short`'s sweep, run into `work`; returns its output folder."""
    def run(work: Path) -> Path:
        spec = yaml.safe_load((ROOT / sweep).read_text())
        base = (ROOT / sweep).parent
        for key in ("scenario", "scenarios"):
            if key in spec:
                spec[key] = str((base / spec[key]).resolve()) if isinstance(spec[key], str) else \
                    [str((base / s).resolve()) for s in spec[key]]
        if scenarios is not None:
            spec["scenarios"] = [s for s in spec["scenarios"] if Path(s).stem in scenarios]
        spec["seeds"] = seeds
        spec["set"] = {**spec.get("set", {}), "duration_s": duration_s, "runtime.transport": "inprocess"}
        spec["recording"] = False
        work.mkdir(parents=True, exist_ok=True)
        f = work / "short.yaml"
        f.write_text(yaml.safe_dump(spec, sort_keys=False))
        subprocess.run([sys.executable, "-m", "testbed", "sweep", str(f), "--out", str(work / "out"), "--no-progress"],
                       check=True, cwd=ROOT, capture_output=True, text=True)
        return work / "out"
    return run


def _sweep_md(out: Path) -> str:
    return (out / "summary.md").read_text().strip() + "\n"


def _laws_md(sweeps: list[tuple[str, Path]], metrics: list[str], scenarios: list[str], seeds: list[int] | None = None) -> str:
    """One table of several sweeps' runs, a row per scenario and law, the spread over its
    measured runs of `metrics`, taken from the runs' metrics.json (so that sweeps tabulating
    other columns can stand side by side). A sweep's label is its law, or (`"column:NAME"`) the
    results.csv column whose value is: a sweep over laws gives a row per law. `seeds`: only
    those (the same seeds in every row)."""
    points, rows = [], []
    results = []
    for label, out in sweeps:
        results.append((label, out, [r for r in _results(out) if seeds is None or int(r["seed"]) in seeds]))
    for name in scenarios:
        for label, out, done in results:
            here = [r for r in done if r["scenario"] == name]
            for law in dict.fromkeys(_law(label, r) for r in here):
                i = len(points)
                points.append({"scenario": name, "law": law})
                for r in (r for r in here if _law(label, r) == law):
                    m = _run_metrics(out, r["run_id"]) if r["status"] in MEASURED else {}
                    rows.append(RunRow(r["run_id"], i, points[i], int(r["seed"]), r["status"], None, choose(m, metrics) if m else {}))
    # A wildcard metric names its columns as the runs spell them, in the order they come.
    columns = list(dict.fromkeys(k for r in rows for k in r.metrics))
    return markdown_table(summarise(rows, points), ["scenario", "law"], columns)


def _results(out: Path) -> list[dict[str, str]]:
    """A sweep folder's results.csv, a dict per run."""
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def _run_metrics(out: Path, run_id: str) -> dict:
    """One run's metrics.json in a sweep folder."""
    return json.loads((out / "runs" / run_id / "metrics.json").read_text())


def _measured_runs(out: Path, scenario: str) -> list[dict[str, str]]:
    """The runs of `scenario` in a sweep folder that have metrics, by seed."""
    return sorted((r for r in _results(out) if r["scenario"] == scenario and r["status"] in MEASURED),
                  key=lambda r: int(r["seed"]))


def _measured(out: Path, metric: str, scenario: str) -> dict[int, float]:
    """seed -> `metric` of each measured run of `scenario` in a sweep's folder."""
    got = {int(r["seed"]): choose(_run_metrics(out, r["run_id"]), [metric])[metric] for r in _measured_runs(out, scenario)}
    return {k: float(v) for k, v in got.items() if v is not None}


def _paired_md(base: tuple[str, Path], other: tuple[str, Path], metric: str, scenarios: list[str]) -> str:
    """`other` against `base` seed by seed (the seeds both measured): on how many it ends lower,
    the mean and the extremes of other - base. A paired difference, because the seed (the
    sensors' noise) moves both laws alike and the spread over seeds hides what the law changes."""
    lines = [f"| `scenario` | seeds in both | {other[0]} lower | mean {other[0]} - {base[0]} | "
             f"largest drop (seed) | largest rise (seed) |", "| --- | --- | --- | --- | --- | --- |"]
    for name in scenarios:
        a, b = _measured(base[1], metric, name), _measured(other[1], metric, name)
        seeds = sorted(set(a) & set(b))
        if not seeds:
            continue
        d = {k: b[k] - a[k] for k in seeds}
        lo, hi = min(seeds, key=d.get), max(seeds, key=d.get)
        lines.append(f"| {name} | {len(seeds)} | {sum(v < 0 for v in d.values())} | {sum(d.values()) / len(d):.3g} | "
                     f"{d[lo]:.3g} ({lo}) | {d[hi]:.3g} ({hi}) |")
    return "\n".join(lines) + "\n"


def _law(label: str, row: dict[str, str]) -> str:
    return row[label.removeprefix("column:")] if label.startswith("column:") else label


_ESCAPE_METRICS = ["coverage.final_coverage_error", "coverage.final_reachable_error",
                   "coverage.time_to_satisfactory_reachable_s", "coverage.time_inside_r_s",
                   "coverage.time_pair_beyond_R_hat_s", "contact_events", "robots.*.time_outside_arena_s"]


def _escape_md(thesis: Path, escape: Path) -> str:
    scenarios = ["exp1", "exp2", "exp3"]
    return (_laws_md([("thesis", thesis), ("escape", escape)], _ESCAPE_METRICS, scenarios) + "\n"
            + _paired_md(("thesis", thesis), ("escape", escape), "coverage.final_coverage_error", scenarios))


_EXP5_METRICS = ["coverage.final_coverage_error", "coverage.time_inside_r_s", "contact_events",
                 "robots.*.min_distance_to_robot_m", "robots.*.contacts"]


def _exp5_md(thesis: Path, modified: Path) -> str:
    return (_laws_md([("thesis", thesis), ("modified", modified)], _EXP5_METRICS, ["exp5"]) + "\n"
            + _first_contacts_md([("thesis", thesis), ("modified", modified)], "exp5"))


def _first_contacts_md(sweeps: list[tuple[str, Path]], scenario: str) -> str:
    """Per law, the seeds whose first contact came before the run's first mocap link fault
    (robot 2's cut in experiment 5: after it the halted robot is driven into, as in the thesis)."""
    lines = ["| `law` | runs | a contact before the link is cut | first contact by seed, s (cut at) |", "| --- | --- | --- | --- |"]
    for label, out in sweeps:
        firsts = []  # (seed, first contact or None, the run's first link cut)
        for r in _measured_runs(out, scenario):
            faults = yaml.safe_load((out / "runs" / r["run_id"] / "scenario.resolved.yaml").read_text())["mocap"]["link_faults"]
            first = min((e["t_s"] for e in _run_metrics(out, r["run_id"])["contact_events"]), default=None)
            firsts.append((int(r["seed"]), first, min((f["start_s"] for f in faults), default=float("inf"))))
        if not firsts:
            continue
        before = sum(t is not None and t < cut for _, t, cut in firsts)
        cells = ", ".join(f"{seed}: {'–' if t is None else f'{t:.1f}'}" for seed, t, _ in firsts)
        cuts = ", ".join(f"{c:g}" for c in dict.fromkeys(cut for *_, cut in firsts))
        lines.append(f"| {label} | {len(firsts)} | {before} | {cells} ({cuts}) |")
    return "\n".join(lines) + "\n"


def _exp5_short(work: Path) -> str:
    thesis = _sweep_run("sweeps/thesis_seeds.yaml", [1], 3.0, ["exp5"])(work / "thesis")
    modified = _sweep_run("sweeps/exp5_inner_value.yaml", [1], 3.0)(work / "modified")
    return _exp5_md(thesis, modified)


_HEADING_METRICS = ["coverage.final_coverage_error", "coverage.time_to_satisfactory_s", "coverage.time_inside_r_s",
                    "coverage.time_pair_beyond_R_hat_s", "robots.r1.distance_travelled_m", "contact_events"]
_HEADING_SEEDS = [1, 2, 3]


def _heading_md(thesis: Path, laws: Path, scenarios: tuple[str, ...] = ("exp1", "exp2", "exp3", "exp4")) -> str:
    return _laws_md([("resultant", thesis), ("column:robots.r1.agent.params.heading", laws)], _HEADING_METRICS,
                    list(scenarios), _HEADING_SEEDS)


def _heading_short(work: Path) -> str:
    # exp1-3 are alike for the first seconds (the gyro calibration): exp1 stands for them
    thesis = _sweep_run("sweeps/thesis_seeds.yaml", [1], 3.0, ["exp1", "exp4"])(work / "thesis")
    laws = _sweep_run("sweeps/heading_laws.yaml", [1], 3.0, ["exp1", "exp4"])(work / "laws")
    return _heading_md(thesis, laws, ("exp1", "exp4"))


def _escape_short(work: Path) -> str:
    thesis = _sweep_run("sweeps/thesis_seeds.yaml", [1], 3.0, ["exp1"])(work / "thesis")
    escape = _sweep_run("sweeps/escape_seeds.yaml", [1], 3.0, ["exp1"])(work / "escape")
    return _escape_md(thesis, escape)


def _closing_md(out: Path) -> str:
    c = json.loads((out / "tracking_closing.json").read_text())
    names = {"distance+bearing": "distance and bearing", "bearing only": "bearing only", "distance only": "distance only"}
    n = len(c["steps"]) - 1
    cols = [0, n // 2, n]
    dt = 0.1  # the paper's setup (b) step, s
    lines = ["| sensor | " + " | ".join(f"{k * dt:g} s" for k in cols) + " |", "| --- |" + " --- |" * len(cols)]
    for s in c["sensors"]:
        cells = [f"{s['distance_m'][k]:.1f} m" + ("" if k == 0 else f" ({s['pursuit_m'][k]:.1f})") for k in cols]
        lines.append(f"| {names[s['model']]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _closing_short(work: Path) -> str:
    subprocess.run([sys.executable, "tools/reproduce_tracking.py", "--out", str(work), "--runs", "2", "--skip-mc",
                    "--skip-timing"], check=True, cwd=ROOT, capture_output=True, text=True)
    return _closing_md(work)


def _tracking_mc_md(out: Path) -> str:
    """The §VI Monte-Carlo results: per method, each setup's final and time-averaged tr(P_pp)
    and time-averaged RMS error, from reproduce_tracking.py's tracking_mc.json."""
    mc = json.loads((out / "tracking_mc.json").read_text())
    setups = [("a", mc["a_two_sensors"]), ("b", mc["b_three_sensors"])]
    runs = setups[0][1]["runs"]
    head = "| method | " + " | ".join(f"({k}) final tr(P) | ({k}) mean tr(P) | ({k}) mean RMS error" for k, _ in setups) + " |"
    lines = [head, "| --- |" + " --- |" * (3 * len(setups))]
    for m in setups[0][1]["methods"]:
        cells = []
        for _, block in setups:
            r = block["methods"][m]
            cells += [f"{r['final_mean_trace_m2']:.3f} m²", f"{r['time_averaged_trace_m2']:.3f} m²",
                      f"{r['time_averaged_rms_error_m']:.3f} m"]
        lines.append(f"| {m.upper()} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + f"\n\nMeans over {runs} seeded runs per method and setup (the same runs for every method).\n"


def _tracking_mc_short(work: Path) -> str:
    subprocess.run([sys.executable, "tools/reproduce_tracking.py", "--out", str(work), "--runs", "2", "--skip-closing",
                    "--skip-timing"], check=True, cwd=ROOT, capture_output=True, text=True)
    return _tracking_mc_md(work)


def _table_i_md(out: Path) -> str:
    """Table I: CPU ms per planning step and per filter update against M, the paper's planning
    times beside ours, from reproduce_tracking.py's tracking_timing.json."""
    t = json.loads((out / "tracking_timing.json").read_text())
    ms = lambda v: "" if v is None else f"{v * 1e3:.3g}" if v < 1.0 else f"{v * 1e3:.0f}"  # noqa: E731
    lines = ["| M | GSR | GSR, paper | filter update | GDC | GDC, paper | RM | RM, paper | GBES | GBES, paper |",
             "| --- |" + " --- |" * 9]
    for m, row in t["rows"].items():
        ref = t["paper_table_i"].get(m, {})
        ours = lambda k: ms(row[k]["median_s"]) if row[k] else ""  # noqa: E731
        lines.append(f"| {m} | {ours('gsr')} | {ms(ref.get('gsr'))} | {ms(row['update']['median_s'])} | {ours('gdc')} | "
                     f"{ms(ref.get('gdc'))} | {ours('rm')} | {ms(ref.get('rm'))} | {ours('gbes')} | {ms(ref.get('gbes'))} |")
    load = t["load_average_1min"]
    return ("\n".join(lines) + f"\n\nMilliseconds of CPU time per call, the median over {t['repeats']} interleaved repeats of "
            f"{t['steps_per_size']} steps; the paper's in MATLAB on its 2011 PC. Measured on {t['machine']}, the load "
            f"average over the last minute {load[0]} at the start and {load[-1]} at the end.\n")


def _x(v: float | None) -> str:
    return "" if v is None else f"{v:.2f}x"


def _robotarium_examples_md(out: Path) -> str:
    """The Robotarium's public examples, kinematic against the testbed, from the tool's folder."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("robotarium_examples", ROOT / "tools" / "robotarium_examples.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    return tool.markdown(json.loads((Path(out) / "examples.json").read_text()))


def _performance_md(physics: Path, runtime: Path) -> str:
    """The performance table from the two benchmarks' JSON (bench_physics.py at 1 kHz,
    bench_runtime.py): every cell a ratio or a time one of them printed, the machine they ran on
    under it."""
    ph, rt = json.loads(physics.read_text()), json.loads(runtime.read_text())
    sim = {r["robots"]: r for r in ph["results"] if r["physics_hz"] == 1000}
    # One row per robot count and transport: the repeated cases give both transports in one
    # record (the in-process figures prefixed), the scaling cases a record each.
    runs = {(r["robots"], r["transport"]): r for r in rt["many_robots"]}
    for r in rt["results"]:
        runs[(r["robots"], "udp")] = {**r, "started": True}
        runs[(r["robots"], "inprocess")] = {"started": True, "ratio": r["inprocess_ratio"], "full_stack_rtf": r["inprocess_rtf"],
                                            "cpu_s_per_sim_s": r["inprocess_cpu_s_per_sim_s"],
                                            "startup_s": r["inprocess_startup_s"], "deadline_misses": None}  # counted over UDP only
    counts = sorted(set(sim) | {n for n, _ in runs})

    def cells(fn):
        return " | ".join(fn(n) for n in counts)

    def ratio(n, transport):
        r = runs.get((n, transport))
        if r is None:
            return ""
        if not r["started"]:
            return f"did not start ({r['error'][:40]})"
        vs = f" vs {_x(r['bare_physics_rtf'])}" if transport == "udp" else ""
        return f"{r['ratio']:.2f} ({_x(r['full_stack_rtf'])}{vs})"

    def pair(n, key, unit=""):
        a, b = (runs.get((n, t), {}).get(key) for t in ("udp", "inprocess"))  # None where a run did not start
        return "" if a is None or b is None else f"{a:.3g}{unit} / {b:.3g}{unit}"

    def misses(n):
        rs = [r for (m, _), r in runs.items() if m == n]
        return "" if not rs else str(sum(r["deadline_misses"] or 0 for r in rs))

    fresh = {(r["robots"], r["transport"]): r for r in rt.get("fresh_command", [])}

    def fresh_cell(n):
        a, b = fresh.get((n, "udp")), fresh.get((n, "inprocess"))
        if a is None or b is None or a["startup_s"] is None or b["startup_s"] is None:
            return ""
        return f"{a['startup_s']:.3g} s, {a['command_s']:.3g} s / {b['startup_s']:.3g} s, {b['command_s']:.3g} s"

    head = "| measure | " + " | ".join(f"{n} robots" for n in counts) + " |"
    lines = [head, "| --- |" + " --- |" * len(counts),
             "| simulator / PyBullet stepping alone, 1 kHz (simulator speed) | "
             + cells(lambda n: f"{sim[n]['ratio']['wall']:.2f} ({_x(sim[n]['simulator']['sim_s_per_wall_s'])} real time)" if n in sim else "") + " |",
             "| full stack (UDP, lockstep, recording on) / simulator | " + cells(lambda n: ratio(n, "udp")) + " |",
             "| in-process / simulator | " + cells(lambda n: ratio(n, "inprocess")) + " |",
             "| CPU s per sim s, UDP / in-process (every process of the run) | "
             + cells(lambda n: pair(n, "cpu_s_per_sim_s")) + " |",
             "| start-up to the first tick, UDP / in-process (in the benchmark's process, its imports done) | "
             + cells(lambda n: pair(n, "startup_s", " s")) + " |",
             "| a fresh `testbed run` of 1 s: start-up to the first tick, whole command, UDP / in-process | "
             + cells(fresh_cell) + " |",
             "| deadline misses | " + cells(misses) + " |"]
    machine = (f"Measured {ph.get('date', '?')} on {ph.get('machine', '?')}, {ph['cpus']} CPUs, Python {ph['python']}, "
               f"PyBullet API {ph['pybullet_api']}; the load average over the last minute as each ended, its own "
               f"processes counted: {ph['load_average_1min']} (physics), {rt['load_average_1min']} (runtime).")
    return "\n".join(lines) + "\n\n" + machine + "\n"


TABLES = {t.name: t for t in (
    Table("mocap_latency", ("testbed sweep sweeps/mocap_latency.yaml --out runs/sweeps/mocap_latency",),
          _sweep_short("sweeps/mocap_latency.yaml", [1], 3.0), _sweep_md),  # 3 s: past the gyro calibration
    Table("tracking_seeds", ("testbed sweep sweeps/tracking_seeds.yaml --out runs/sweeps/tracking_seeds",),
          _sweep_short("sweeps/tracking_seeds.yaml", [0], 3.0), _sweep_md),
    Table("thesis_seeds", ("testbed sweep sweeps/thesis_seeds.yaml --out runs/sweeps/thesis_seeds",),
          _sweep_short("sweeps/thesis_seeds.yaml", [1], 3.0), _sweep_md),
    # The escape's rows beside the thesis law's for the same experiments: two sweeps, one table.
    Table("escape_seeds", ("testbed sweep sweeps/thesis_seeds.yaml --out runs/sweeps/thesis_seeds",
                           "testbed sweep sweeps/escape_seeds.yaml --out runs/sweeps/escape_seeds"),
          _escape_short, _escape_md),
    # The resultant law's runs are the thesis sweep's (its default law), beside the two others'.
    Table("heading_laws", ("testbed sweep sweeps/thesis_seeds.yaml --out runs/sweeps/thesis_seeds",
                           "testbed sweep sweeps/heading_laws.yaml --out runs/sweeps/heading_laws"),
          _heading_short, _heading_md),
    # Experiment 5's avoidance value inside r: the thesis's (the thesis sweep's runs) and the push kept.
    Table("exp5_inner_value", ("testbed sweep sweeps/thesis_seeds.yaml --out runs/sweeps/thesis_seeds",
                               "testbed sweep sweeps/exp5_inner_value.yaml --out runs/sweeps/exp5_inner_value"),
          _exp5_short, _exp5_md),
    # Timings: no short version (a busy machine moves them); the benchmarks print every cell.
    Table("performance", ("python tools/bench_physics.py --hz 1000 > runs/bench_physics.json",
                          "python tools/bench_runtime.py --repeats 3 > runs/bench_runtime.json"),
          None, _performance_md),
    # It needs the Robotarium's own package, which CI does not install: no short version.
    Table("robotarium_examples", ("python tools/robotarium_examples.py --examples robotarium_python_simulator/rps/examples "
                                  "--out runs/robotarium_examples",), None, _robotarium_examples_md),
    Table("tracking_closing", ("python tools/reproduce_tracking.py --out runs/tracking_paper --skip-mc --skip-timing",),
          _closing_short, _closing_md),
    Table("tracking_mc", ("python tools/reproduce_tracking.py --out runs/tracking_paper --skip-closing --skip-timing",),
          _tracking_mc_short, _tracking_mc_md),
    # Timings: no short version.
    Table("tracking_table_i", ("python tools/reproduce_tracking.py --out runs/tracking_paper --skip-mc --skip-closing",),
          None, _table_i_md),
)}

_BLOCK = re.compile(r"<!-- table: (?P<name>[\w-]+) -->\n(?P<body>.*?)<!-- /table -->", re.S)


def text_blocks(text: str) -> dict[str, str]:
    """NAME -> the Markdown between its markers in one page's text."""
    return {m["name"]: m["body"] for m in _BLOCK.finditer(text)}


def page_blocks() -> dict[str, tuple[Path, str]]:
    """NAME -> (the page holding its block, the block's Markdown)."""
    found: dict[str, tuple[Path, str]] = {}
    for page in pages():
        for name, body in text_blocks(page.read_text()).items():
            if name in found:
                raise SystemExit(f"table {name} has a block on {found[name][0].relative_to(ROOT)} and on {page.relative_to(ROOT)}")
            found[name] = (page, body)
    return found


_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
#: How far a short version's figure may move before its table counts as stale. Lockstep runs
#: repeat to the bit on one machine, but another CPU may take other vector paths in numpy and
#: differ in the last bits, which a few seconds of robots can grow; a change of the code that
#: matters moves the figures by more.
REL_TOL = 0.02


def same_table(a: str, b: str, rel: float = REL_TOL) -> bool:
    """The same text once the numbers are taken out, and every number within ``rel`` of its peer."""
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return False
    for x, y in zip(map(float, _NUMBER.findall(a)), map(float, _NUMBER.findall(b))):
        if abs(x - y) > rel * max(abs(x), abs(y)) + 1e-12:
            return False
    return True


def write(name: str, srcs: list[Path]) -> None:
    t = TABLES[name]
    blocks = page_blocks()
    if name not in blocks:
        raise SystemExit(f"no page has a block <!-- table: {name} --> ... <!-- /table -->")
    page = blocks[name][0]
    text = page.read_text()
    if len(srcs) != len(t.commands):
        raise SystemExit(f"table {name}: --from takes {len(t.commands)} folder(s), the outputs of "
                         + ", then ".join(f"`{c}`" for c in t.commands))
    body = t.render(*srcs)
    text = _BLOCK.sub(lambda m: m.group(0) if m["name"] != name else f"<!-- table: {name} -->\n{body}<!-- /table -->", text)
    page.write_text(text)
    where = page.relative_to(ROOT)
    if t.short is None:
        print(f"{where}: table {name} from {', '.join(map(str, srcs))} (timings: no short version)")
        return
    with tempfile.TemporaryDirectory() as d:
        SNAPSHOTS.mkdir(parents=True, exist_ok=True)
        (SNAPSHOTS / f"{name}.md").write_text(t.short(Path(d)))
    print(f"{where}: table {name} from {', '.join(map(str, srcs))}; short version kept in {SNAPSHOTS / (name + '.md')}")


def check(names: list[str]) -> list[str]:
    """Problems found (empty: every table is what its command prints)."""
    problems = []
    blocks = page_blocks()
    for name in names or sorted(TABLES):
        t = TABLES[name]
        if name not in blocks:
            problems.append(f"{name}: no page has a <!-- table: {name} --> block")
            continue
        page, block = blocks[name]
        for c in t.commands:
            if c not in page.read_text():
                problems.append(f"{name}: {page.relative_to(ROOT)} does not print its command `{c}`")
        if t.short is None:
            continue
        snap = SNAPSHOTS / f"{name}.md"
        if not snap.exists():
            problems.append(f"{name}: no short version kept ({snap}): run `python tools/doc_tables.py write {name} --from DIR`")
            continue
        with tempfile.TemporaryDirectory() as d:
            now = t.short(Path(d))
        if not same_table(now, snap.read_text()):
            problems.append(f"{name}: the short version now prints\n{now}instead of\n{snap.read_text()}"
                            f"the table is stale: run " + ", ".join(f"`{c}`" for c in t.commands)
                            + f", then `python tools/doc_tables.py write {name} --from DIR ...`")
        header = lambda md: md.splitlines()[0] if md.strip() else ""  # noqa: E731
        if header(block) != header(now):
            problems.append(f"{name}: the table's columns are not the command's:\n{header(block)}\n{header(now)}")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="paste a table from its full command's output folder; refresh its short version")
    w.add_argument("name", choices=sorted(TABLES))
    w.add_argument("--from", dest="src", type=Path, nargs="+", required=True,
                   help="the full commands' output folders, in the order the table names its commands")
    c = sub.add_parser("check", help="run every short version; fail if one differs from what the table was made with")
    c.add_argument("names", nargs="*", default=[], help=f"tables to check (default: all of {sorted(TABLES)})")
    args = ap.parse_args(argv)
    if args.cmd == "check" and set(args.names) - set(TABLES):
        ap.error(f"unknown table(s) {sorted(set(args.names) - set(TABLES))}: choose from {sorted(TABLES)}")
    if args.cmd == "write":
        write(args.name, args.src)
        return 0
    problems = check(args.names)
    print("\n".join(problems) if problems else f"{len(args.names or TABLES)} tables match their commands")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
