"""Throughput of `testbed sweep` on this machine, as JSON: runs per hour of a thesis scenario
run serially, by the local backend at its default core budget and at twice it, and by the Ray
backend (a local Ray started for the sweep) on the same runs, with Ray's overhead against local.

    python tools/bench_sweep.py                      # full length (500 s runs): about an hour on 2 cores
    python tools/bench_sweep.py --duration 60 --runs 4

All measurements come from one invocation, one after the other, so the ratios compare like with
like on a noisy machine. Every run is a real full-stack `testbed run` (recordings off).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def sweep_wall(sweep: Path, out: Path, *extra: str) -> float:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "testbed", "sweep", str(sweep), "--out", str(out), "--no-progress", *extra],
                       capture_output=True, text=True, cwd=ROOT)
    if p.returncode != 0:
        raise SystemExit(f"sweep {' '.join(extra)} exited {p.returncode}:\n{p.stderr[-3000:]}")
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "thesis" / "exp1.yaml")
    ap.add_argument("--duration", type=float, default=None, help="sim seconds per run (default: the scenario's)")
    ap.add_argument("--runs", type=int, default=4, help="runs per measurement (seeds 1..N)")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray measurement")
    args = ap.parse_args()

    from testbed.batch import cores, run_cost
    from testbed.scenario import load_scenario

    overrides = {"expect": []} | ({"duration_s": args.duration} if args.duration else {})
    scn = load_scenario(args.scenario, [f"{k}={json.dumps(v)}" for k, v in overrides.items()])
    cost = run_cost(scn)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sweep = tmp / "bench.yaml"
        sweep.write_text(yaml.safe_dump({"scenario": str(args.scenario.resolve()), "set": overrides,
                                         "seeds": {"start": 1, "count": args.runs}, "recording": False,
                                         "metrics": ["coverage.final_coverage_error"]}))
        walls = {"serial": sweep_wall(sweep, tmp / "serial", "--workers", str(cost)),
                 "local": sweep_wall(sweep, tmp / "local"),
                 "local_2x_budget": sweep_wall(sweep, tmp / "local2", "--workers", str(2 * cores()))}
        if not args.no_ray and importlib.util.find_spec("ray"):
            walls["ray"] = sweep_wall(sweep, tmp / "ray", "--backend", "ray", "--workers", str(cores()))
    per_hour = {k: 3600.0 * args.runs / w for k, w in walls.items()}
    print(json.dumps({
        "scenario": str(args.scenario.relative_to(ROOT) if args.scenario.is_relative_to(ROOT) else args.scenario),
        "sim_s_per_run": scn.duration_s, "runs": args.runs, "cores": cores(), "cores_per_run": cost,
        "wall_s": {k: round(v, 1) for k, v in walls.items()},
        "runs_per_hour": {k: round(v, 1) for k, v in per_hour.items()},
        "local_over_serial": round(walls["serial"] / walls["local"], 3),
        "ray_overhead": round(walls["ray"] / walls["local"] - 1.0, 3) if "ray" in walls else None,
    }, indent=1))


if __name__ == "__main__":
    main()
