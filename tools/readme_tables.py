"""The README's results tables, generated from the commands that measure them, and their check.

Each results table in README.md sits between ``<!-- table: NAME -->`` and ``<!-- /table -->``,
and NAME is an entry of TABLES: the command that measures it at full length (minutes to hours),
the file that command writes and how it becomes Markdown, and a short version of the same
command (seconds). The short version's Markdown, made by the same code as the table, is kept in
tests/readme_tables/NAME.md, so a change that alters what the command prints shows as a short
version that no longer matches: the table is stale, and is measured and written again.

    python tools/readme_tables.py write NAME --from DIR   # DIR: the full command's output folder
    python tools/readme_tables.py check [NAME ...]        # exit 1 if a short version or a README block differs

Runs are lockstep, so a short version prints the same figures on every run of the same code on
one machine (the sweeps' short versions run in-process: bit-identical to UDP, and immune to a
busy machine); figures are compared within REL_TOL, for another machine's last bits.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import yaml

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SNAPSHOTS = ROOT / "tests" / "readme_tables"


@dataclass(frozen=True)
class Table:
    name: str
    command: str                              # the full measurement, as the README prints it
    short: Callable[[Path], str]              # run the short version into a folder, return its Markdown
    render: Callable[[Path], str]             # Markdown from the full command's output folder


def _sweep_short(sweep: str, seeds: list[int], duration_s: float, scenarios: list[str] | None = None) -> Callable[[Path], str]:
    """The sweep on `seeds` for `duration_s` of sim time, in-process; `scenarios` (names) keeps
    those of a multi-scenario sweep."""
    def run(work: Path) -> str:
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
        f = work / "short.yaml"
        f.write_text(yaml.safe_dump(spec, sort_keys=False))
        subprocess.run([sys.executable, "-m", "testbed", "sweep", str(f), "--out", str(work / "out"), "--no-progress"],
                       check=True, cwd=ROOT, capture_output=True, text=True)
        return _sweep_md(work / "out")
    return run


def _sweep_md(out: Path) -> str:
    return (out / "summary.md").read_text().strip() + "\n"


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


TABLES = {t.name: t for t in (
    Table("mocap_latency", "testbed sweep sweeps/mocap_latency.yaml --out runs/sweeps/mocap_latency",
          _sweep_short("sweeps/mocap_latency.yaml", [1], 3.0), _sweep_md),  # 3 s: past the gyro calibration
    Table("tracking_seeds", "testbed sweep sweeps/tracking_seeds.yaml --out runs/sweeps/tracking_seeds",
          _sweep_short("sweeps/tracking_seeds.yaml", [0], 3.0), _sweep_md),
    Table("thesis_seeds", "testbed sweep sweeps/thesis_seeds.yaml --out runs/sweeps/thesis_seeds",
          _sweep_short("sweeps/thesis_seeds.yaml", [1], 3.0), _sweep_md),
    Table("heading_laws", "testbed sweep sweeps/heading_laws.yaml --out runs/sweeps/heading_laws",
          # exp1-3 are alike for the first seconds (the gyro calibration): exp1 stands for them
          _sweep_short("sweeps/heading_laws.yaml", [1], 3.0, ["exp1", "exp4"]), _sweep_md),
    Table("tracking_closing", "python tools/reproduce_tracking.py --out runs/tracking_paper --skip-mc --skip-timing",
          _closing_short, _closing_md),
)}

_BLOCK = re.compile(r"<!-- table: (?P<name>[\w-]+) -->\n(?P<body>.*?)<!-- /table -->", re.S)


def readme_blocks(text: str) -> dict[str, str]:
    """NAME -> the Markdown between its markers in the README."""
    return {m["name"]: m["body"] for m in _BLOCK.finditer(text)}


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


def write(name: str, src: Path) -> None:
    t = TABLES[name]
    text = README.read_text()
    if name not in readme_blocks(text):
        raise SystemExit(f"README.md has no block <!-- table: {name} --> ... <!-- /table -->")
    body = t.render(src)
    text = _BLOCK.sub(lambda m: m.group(0) if m["name"] != name else f"<!-- table: {name} -->\n{body}<!-- /table -->", text)
    README.write_text(text)
    with tempfile.TemporaryDirectory() as d:
        SNAPSHOTS.mkdir(parents=True, exist_ok=True)
        (SNAPSHOTS / f"{name}.md").write_text(t.short(Path(d)))
    print(f"README.md: table {name} from {src}; short version kept in {SNAPSHOTS / (name + '.md')}")


def check(names: list[str]) -> list[str]:
    """Problems found (empty: every table is what its command prints)."""
    problems = []
    blocks = readme_blocks(README.read_text())
    for name in names or sorted(TABLES):
        t = TABLES[name]
        if name not in blocks:
            problems.append(f"{name}: README.md has no <!-- table: {name} --> block")
            continue
        if t.command not in README.read_text():
            problems.append(f"{name}: README.md does not print its command `{t.command}`")
        snap = SNAPSHOTS / f"{name}.md"
        if not snap.exists():
            problems.append(f"{name}: no short version kept ({snap}): run `python tools/readme_tables.py write {name} --from DIR`")
            continue
        with tempfile.TemporaryDirectory() as d:
            now = t.short(Path(d))
        if not same_table(now, snap.read_text()):
            problems.append(f"{name}: the short version now prints\n{now}instead of\n{snap.read_text()}"
                            f"the README table is stale: run `{t.command}`, then "
                            f"`python tools/readme_tables.py write {name} --from DIR`")
        header = lambda md: md.splitlines()[0] if md.strip() else ""  # noqa: E731
        if header(blocks[name]) != header(now):
            problems.append(f"{name}: the README table's columns are not the command's:\n{header(blocks[name])}\n{header(now)}")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="paste a table from its full command's output folder; refresh its short version")
    w.add_argument("name", choices=sorted(TABLES))
    w.add_argument("--from", dest="src", type=Path, required=True, help="the full command's output folder")
    c = sub.add_parser("check", help="run every short version; fail if one differs from what the table was made with")
    c.add_argument("names", nargs="*", default=[], help=f"tables to check (default: all of {sorted(TABLES)})")
    args = ap.parse_args(argv)
    if args.cmd == "check" and set(args.names) - set(TABLES):
        ap.error(f"unknown table(s) {sorted(set(args.names) - set(TABLES))}: choose from {sorted(TABLES)}")
    if args.cmd == "write":
        write(args.name, args.src)
        return 0
    problems = check(args.names)
    print("\n".join(problems) if problems else f"{len(args.names or TABLES)} README tables match their commands")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
