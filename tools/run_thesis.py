"""Run the thesis's five coverage experiments at full length and print what the thesis reports
next to ours, as JSON (one line per experiment as it finishes, then the table).

Thesis: 1-3 safe but stuck, coverage incomplete; 4 reaches e < 0.001 at T = 489.936 s;
5 robot 2 disabled late (broken mocap link), coverage incomplete.

    python tools/run_thesis.py [--exp 1 2 3 4 5] [--out runs/thesis] [--duration S]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from testbed.runner import run_scenario
from testbed.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
THESIS = {1: "safe, proximity held, stuck, coverage incomplete", 2: "still stuck", 3: "still stuck",
          4: "e < 0.001 at T = 489.936 s", 5: "robot 2 disabled late, coverage incomplete"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--exp", type=int, nargs="+", default=[1, 2, 3, 4, 5], choices=[1, 2, 3, 4, 5])
    ap.add_argument("--out", type=Path, default=Path("runs/thesis"))
    ap.add_argument("--duration", type=float, default=None)
    args = ap.parse_args(argv)
    rows = []
    for k in args.exp:
        overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
        scn = load_scenario(ROOT / "scenarios" / "thesis" / f"exp{k}.yaml", overrides)
        m = run_scenario(scn, args.out / f"exp{k}", progress=False)
        cov = m["coverage"]
        row = {
            "experiment": k, "thesis": THESIS[k], "sim_time_s": m["sim_time_s"],
            "final_coverage_error": round(cov["final_coverage_error"], 5),
            "time_to_e_below_0.001_s": cov["time_to_satisfactory_s"],
            "contacts": len(m["contact_events"]),
            "min_robot_distance_m": round(min(r["min_distance_to_robot_m"] for r in m["robots"].values()), 3),
            "min_obstacle_distance_m": min((r["min_distance_to_obstacle_m"] for r in m["robots"].values()
                                            if r["min_distance_to_obstacle_m"] is not None), default=None),
            "time_inside_r_s": round(cov["time_inside_r_s"], 2),
            "time_pair_beyond_R_hat_s": round(cov["time_pair_beyond_R_hat_s"], 2),
            "halts": {rid: r["agent"]["halts"] for rid, r in m["robots"].items()},
            "real_time_factor": round(m["real_time_factor"], 2),
            "outputs": str(args.out / f"exp{k}"),
        }
        print(json.dumps(row), flush=True)
        rows.append(row)
    print(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
