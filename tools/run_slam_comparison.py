"""The active-SLAM comparison on the full stack: scenarios/slam/{circle,greedy,multistep}{3,7}.yaml
over a few seeds (real processes, PyBullet, UDP), each planner on the same beacons and seeds.

Prints, per beacon set and planner, the final tr(P)/M (mean and per seed), the robot's RMS error
against the truth with the dead-reckoning one beside it, the beacons' final RMS error, the mean
NEES / M and the planning time per step; then whether the paper's ordering (multi-step <= greedy,
multi-step < circle) holds in the means and per seed. Writes ``--out``/slam_comparison.json and
leaves each run's folder (recording.rrd, metrics.json, summary.png) under ``--out``.

Usage::

    python tools/run_slam_comparison.py --out runs/slam_comparison                  # seeds 0 1 2
    python tools/run_slam_comparison.py --out runs/slam_comparison --seeds 0 1 2 3 4 --jobs 2
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PLANNERS = ("circle", "greedy", "multistep")
BEACONS = (3, 7)


def _run(job: tuple) -> dict:
    planner, beacons, seed, out = job
    folder = out / f"{planner}{beacons}_seed{seed}"
    scn = ROOT / "scenarios" / "slam" / f"{planner}{beacons}.yaml"
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "testbed.cli", "run", str(scn), "--out", str(folder), "--overwrite",
                          "--seed", str(seed), "--no-progress"], capture_output=True, text=True, cwd=ROOT)
    if res.returncode != 0:
        raise RuntimeError(f"{scn.name} seed {seed}: exit {res.returncode}\n{res.stderr[-2000:]}")
    m = json.loads((folder / "metrics.json").read_text())
    s = m["slam"]
    return {"planner": planner, "beacons": beacons, "seed": seed, "wall_time_s": time.perf_counter() - t0,
            "real_time_factor": m["real_time_factor"], "warnings": m["warnings"],
            **{k: s[k] for k in ("steps", "final_trace_per_state", "robot_rms_error_m", "robot_final_error_m",
                                 "dead_reckoning_rms_error_m", "dead_reckoning_final_error_m", "beacon_rms_error_m",
                                 "nees_per_state_mean", "nees_inside_99_fraction")},
            "plan_time_mean_s": s["plan_time_per_step_s"]["mean"], "plan_time_max_s": s["plan_time_per_step_s"]["max"]}


def summarise(rows: list[dict]) -> dict:
    out = {}
    for nb in BEACONS:
        cell = {}
        for p in PLANNERS:
            rs = sorted((r for r in rows if r["beacons"] == nb and r["planner"] == p), key=lambda r: r["seed"])
            if not rs:
                continue
            f = np.array([r["final_trace_per_state"] for r in rs])
            cell[p] = {
                "final_trace_per_state_mean": float(f.mean()), "final_trace_per_state_std": float(f.std(ddof=1)) if len(f) > 1 else 0.0,
                "final_trace_per_state_per_seed": dict(zip([r["seed"] for r in rs], f.tolist())),
                **{f"{k}_mean": float(np.mean([r[k] for r in rs])) for k in
                   ("robot_rms_error_m", "dead_reckoning_rms_error_m", "beacon_rms_error_m", "nees_per_state_mean",
                    "nees_inside_99_fraction", "wall_time_s")},
                "plan_time_mean_s": float(np.mean([r["plan_time_mean_s"] or 0.0 for r in rs])),
                "plan_time_max_s": float(max(r["plan_time_max_s"] or 0.0 for r in rs)),
            }
        if all(p in cell for p in PLANNERS):
            seeds = sorted(cell["circle"]["final_trace_per_state_per_seed"])
            per = {p: np.array([cell[p]["final_trace_per_state_per_seed"][s] for s in seeds]) for p in PLANNERS}
            cell["ordering"] = {
                "multistep_le_greedy_mean": bool(cell["multistep"]["final_trace_per_state_mean"] <= cell["greedy"]["final_trace_per_state_mean"]),
                "multistep_lt_circle_mean": bool(cell["multistep"]["final_trace_per_state_mean"] < cell["circle"]["final_trace_per_state_mean"]),
                "seeds_multistep_le_greedy": int(np.sum(per["multistep"] <= per["greedy"])),
                "seeds_multistep_lt_circle": int(np.sum(per["multistep"] < per["circle"])),
                "seeds": len(seeds),
            }
        out[f"{nb}_beacons"] = cell
    return out


def print_table(summary: dict) -> None:
    print(f"\n{'cell':10s} {'planner':10s} {'tr(P)/M mean':>12s} {'(sd)':>9s} {'robot RMS':>9s} {'dead reck.':>10s} "
          f"{'beacon RMS':>10s} {'NEES/M':>7s} {'plan ms':>8s} {'max ms':>7s}")
    for cell_name, cell in summary.items():
        for p in PLANNERS:
            if p not in cell:
                continue
            c = cell[p]
            print(f"{cell_name:10s} {p:10s} {c['final_trace_per_state_mean']:12.5f} {c['final_trace_per_state_std']:9.5f} "
                  f"{c['robot_rms_error_m_mean']:9.3f} {c['dead_reckoning_rms_error_m_mean']:10.3f} "
                  f"{c['beacon_rms_error_m_mean']:10.3f} {c['nees_per_state_mean_mean']:7.2f} "
                  f"{1e3 * c['plan_time_mean_s']:8.1f} {1e3 * c['plan_time_max_s']:7.1f}")
        o = cell.get("ordering")
        if o:
            print(f"{'':10s} ordering: multistep <= greedy in the mean: {o['multistep_le_greedy_mean']} "
                  f"({o['seeds_multistep_le_greedy']}/{o['seeds']} seeds); multistep < circle: "
                  f"{o['multistep_lt_circle_mean']} ({o['seeds_multistep_lt_circle']}/{o['seeds']} seeds)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="output directory (one run folder per scenario and seed)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="scenario seeds (0 1 2)")
    parser.add_argument("--beacons", type=int, nargs="+", default=list(BEACONS), choices=BEACONS)
    parser.add_argument("--jobs", type=int, default=1, help="runs at once (each is three processes; default 1)")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [(p, nb, s, args.out) for nb in args.beacons for s in args.seeds for p in PLANNERS]
    print(f"{len(jobs)} full-stack runs ({len(args.seeds)} seeds x {len(args.beacons)} beacon sets x 3 planners), "
          f"{args.jobs} at a time", file=sys.stderr)
    rows = []
    t0 = time.perf_counter()
    with ThreadPoolExecutor(args.jobs) as pool:
        for k, row in enumerate(pool.map(_run, jobs)):
            rows.append(row)
            print(f"  [{k + 1}/{len(jobs)}] {row['planner']}{row['beacons']} seed {row['seed']}: "
                  f"tr(P)/M {row['final_trace_per_state']:.5f}, {row['wall_time_s']:.0f} s", file=sys.stderr)
    summary = summarise(rows)
    print_table(summary)
    result = {"seeds": args.seeds, "runs": rows, "summary": summary, "wall_time_s": time.perf_counter() - t0,
              "command": "python tools/run_slam_comparison.py " + " ".join(argv if argv is not None else sys.argv[1:])}
    (args.out / "slam_comparison.json").write_text(json.dumps(result, indent=1))
    print(f"\nwrote {args.out / 'slam_comparison.json'} ({result['wall_time_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
