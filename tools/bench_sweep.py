"""Throughput of `testbed sweep` on this machine, as JSON: runs per hour of a thesis scenario
run serially, by the local backend at its default core budget and at twice it, and by the Ray
backend (a private Ray started for the sweep) on the same runs, with Ray's overhead against local.

    python tools/bench_sweep.py                      # full length (500 s runs): about an hour on 2 cores
    python tools/bench_sweep.py --duration 60 --runs 4
    python tools/bench_sweep.py --duration 10 40 --runs 3 --repeats 4 --measure local ray

Every measurement of one invocation runs one after the other, interleaved (each repeat measures
every length and backend in turn, in the opposite order to the repeat before, so that a drift
of the machine's speed falls on both), and the ratios are taken within a repeat; the machine's
load average is reported beside them. Ray's cost is split three ways: its start (once per
sweep, as the sweep reports it), a fixed cost per run (the sweep's time outside its runs'
`testbed run` processes, beyond the local sweep's) and a share (how much longer the runs'
processes themselves take beside Ray's): at two lengths or more, the fixed cost should come out
the same. Every run is a real full-stack `testbed run` (recordings off).
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
MEASURES = ("serial", "local", "local_2x_budget", "ray")


def sweep_wall(sweep: Path, out: Path, *extra: str) -> dict:
    """The sweep's wall time, the sum of its runs' `testbed run` wall times (results.csv wall_s)
    and the Ray start it reported (None without one), in seconds."""
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "testbed", "sweep", str(sweep), "--out", str(out), "--no-progress", *extra],
                       capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"sweep {' '.join(extra)} exited {p.returncode}:\n{p.stderr[-3000:]}")
    started = re.search(r"a private Ray of .* started in ([0-9.]+) s", p.stderr)
    with open(out / "results.csv", newline="") as f:
        runs_s = sum(float(row["wall_s"]) for row in csv.DictReader(f))
    return {"wall_s": wall, "runs_s": runs_s, "start_s": float(started.group(1)) if started else None}


def ray_cost(local: list[dict], ray: list[dict], runs: int) -> dict:
    """Ray's cost beyond local from paired measurements (the i-th of each measured beside the
    other), medians over the pairs: its start [s per sweep], a fixed cost [s per run] and a
    share of the runs' own wall time."""
    fixed = [((r["wall_s"] - r["start_s"] - r["runs_s"]) - (l["wall_s"] - l["runs_s"])) / runs for l, r in zip(local, ray)]
    share = [r["runs_s"] / l["runs_s"] - 1.0 for l, r in zip(local, ray)]
    return {"start_s": round(statistics.median(r["start_s"] for r in ray), 2),
            "fixed_s_per_run": round(statistics.median(fixed), 2), "share": round(statistics.median(share), 3),
            "fixed_s_per_run_each": [round(v, 2) for v in fixed], "share_each": [round(v, 3) for v in share]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "thesis" / "exp1.yaml")
    ap.add_argument("--duration", type=float, nargs="+", default=None,
                    help="sim seconds per run, one or more lengths (default: the scenario's)")
    ap.add_argument("--runs", type=int, default=4, help="runs per measurement (seeds 1..N)")
    ap.add_argument("--repeats", type=int, default=1, help="measure every length and backend this many times, interleaved")
    ap.add_argument("--measure", nargs="+", choices=MEASURES, default=list(MEASURES), help="what to measure (default: all)")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray measurement")
    args = ap.parse_args()

    from testbed.batch import cores, run_cost
    from testbed.scenario import load_scenario

    measures = [m for m in args.measure if m != "ray" or (not args.no_ray and importlib.util.find_spec("ray"))]
    lengths = args.duration or [None]
    cost = None
    by_length: dict[str, dict] = {}
    load = [round(v, 1) for v in os.getloadavg()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sweeps = {}
        for d in lengths:
            overrides = {"expect": []} | ({"duration_s": d} if d else {})
            scn = load_scenario(args.scenario, [f"{k}={json.dumps(v)}" for k, v in overrides.items()])
            cost = run_cost(scn)
            key = f"{scn.duration_s:g}"
            sweeps[key] = tmp / f"bench_{key}.yaml"
            sweeps[key].write_text(yaml.safe_dump({"scenario": str(args.scenario.resolve()), "set": overrides,
                                                   "seeds": {"start": 1, "count": args.runs}, "recording": False,
                                                   "metrics": ["coverage.final_coverage_error"]}))
            by_length[key] = {"sim_s_per_run": scn.duration_s}
        flags = {"serial": ["--workers", str(cost)], "local": [], "local_2x_budget": ["--workers", str(2 * cores())],
                 "ray": ["--backend", "ray", "--workers", str(cores())]}
        done: dict[str, dict[str, list[dict]]] = {key: {m: [] for m in measures} for key in sweeps}
        for rep in range(args.repeats):
            for key, sweep in sweeps.items():
                for m in measures if rep % 2 == 0 else measures[::-1]:
                    done[key][m].append(sweep_wall(sweep, tmp / f"{m}_{key}_{rep}", *flags[m]))
    for key, m in by_length.items():
        m["wall_s"] = {k: [round(v["wall_s"], 1) for v in got] for k, got in done[key].items()}
        w = {k: statistics.median(v) for k, v in m["wall_s"].items()}
        m["runs_per_hour"] = {k: round(3600.0 * args.runs / v, 1) for k, v in w.items()}
        if "serial" in w and "local" in w:
            m["local_over_serial"] = round(w["serial"] / w["local"], 3)
        if "ray" in w and "local" in w:
            pairs = list(zip(done[key]["local"], done[key]["ray"]))
            m["ray_overhead"] = round(statistics.median(r["wall_s"] / l["wall_s"] - 1.0 for l, r in pairs), 3)
            m["ray_overhead_each"] = [round(r["wall_s"] / l["wall_s"] - 1.0, 3) for l, r in pairs]
            m["ray_cost"] = ray_cost(done[key]["local"], done[key]["ray"], args.runs)
    print(json.dumps({
        "scenario": str(args.scenario.relative_to(ROOT) if args.scenario.is_relative_to(ROOT) else args.scenario),
        "runs": args.runs, "repeats": args.repeats, "cores": cores(), "cores_per_run": cost,
        "load_average_before": load, "load_average_after": [round(v, 1) for v in os.getloadavg()],
        "by_length": by_length,
    }, indent=1))


if __name__ == "__main__":
    main()
