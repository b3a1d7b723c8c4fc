"""Run the paper's robot experiment (scenarios/tracking/two_sensors.yaml) on the full stack for
several seeds and print its tracking figures next to what the paper reports, as JSON (one line
per seed as it finishes, then the summary).

Paper (Zhou & Roumeliotis, section VII): error from 0.28 m down to about 0.04 m and below 0.05 m
most of the run; steady-state standard deviation about 0.02 m per axis; the true target inside
the 3-sigma ellipse.

    python tools/run_tracking_experiment.py [--seeds 0 1 2] [--method gsr] [--out runs/tracking]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from testbed.runner import run_scenario
from testbed.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = {"initial_error_m": 0.28, "final_error_m": "about 0.04", "steady_state_sigma_m": "about 0.02 per axis",
         "truth_inside_3sigma": "yes"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--method", default="gsr", choices=["gsr", "gbes", "gdc", "rm"])
    ap.add_argument("--out", type=Path, default=Path("runs/tracking"))
    args = ap.parse_args(argv)
    rows = []
    for seed in args.seeds:
        scn = load_scenario(ROOT / "scenarios" / "tracking" / "two_sensors.yaml",
                            [f"seed={seed}", f"tracking.method={args.method}"])
        m = run_scenario(scn, args.out / f"{args.method}_seed{seed}", progress=False)
        tr = m["tracking"]
        row = {"seed": seed, "method": args.method, **{k: tr[k] for k in (
            "initial_error_m", "final_error_m", "rms_error_second_half_m", "max_error_second_half_m",
            "steady_state_sigma_m", "mean_nees", "inside_3sigma_fraction", "min_distance_to_target_m")},
            "contacts": len(m["contact_events"]), "real_time_factor": round(m["real_time_factor"], 2)}
        print(json.dumps(row), flush=True)
        rows.append(row)
    summary = {
        "paper": PAPER,
        "seeds": len(rows),
        "mean_rms_error_second_half_m": statistics.fmean(r["rms_error_second_half_m"] for r in rows),
        "worst_max_error_second_half_m": max(r["max_error_second_half_m"] for r in rows),
        "mean_steady_state_sigma_m": statistics.fmean(sum(r["steady_state_sigma_m"]) / 2 for r in rows),
        "mean_nees": statistics.fmean(r["mean_nees"] for r in rows),
        "min_inside_3sigma_fraction": min(r["inside_3sigma_fraction"] for r in rows),
        "closest_sensor_target_m": min(min(r["min_distance_to_target_m"].values()) for r in rows),
    }
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
