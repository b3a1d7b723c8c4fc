"""What any controller could reach on a coverage scenario, from its set-up alone, as JSON: the
error floor the obstacles' safety discs make (nodes no robot can sense without going inside r;
the run's own coverage monitor computes it, so these are the figures metrics.json reports), the
dose bound (the least time to e < the satisfactory error for these robots' sensing), and the
best sweep of straight lanes (no turns, no safety terms).

    python tools/coverage_bounds.py scenarios/thesis/exp1.yaml [more scenarios]
"""

from __future__ import annotations

import argparse
import json
import sys

from testbed.coverage.bounds import best_lanes, dose_bound_s
from testbed.runtime.sim_node import coverage_monitor
from testbed.scenario import load_scenario


def bounds(path: str) -> dict:
    scn = load_scenario(path)
    mon = coverage_monitor(scn)
    if mon is None:
        raise SystemExit(f"{path}: coverage is not enabled")
    grid, c_star, target = mon.grid, mon.global_map.map.c_star, mon.satisfactory
    sensing = [trace.params for trace in mon.global_map.traces.values()]
    out = {"scenario": scn.name, "robots": len(sensing), "c_star": c_star, "satisfactory_error": target,
           "keep_out_r_m": mon.r, "unreachable_nodes": int((~mon.reachable).sum()),
           "error_floor": round(mon.error_floor, 5)}
    if all(s == sensing[0] for s in sensing):  # the sweep bounds assume one sensing function for all
        lanes = best_lanes(grid, c_star, sensing[0], len(sensing), target)
        out["dose_bound_s"] = round(dose_bound_s(grid, c_star, sensing[0], len(sensing), target), 1)
        out["best_lanes"] = None if lanes is None else {
            "time_s": round(float(lanes.time_s), 1), "spacing_m": round(lanes.spacing_m, 3),
            "speed_mps": round(lanes.speed_mps, 3), "lanes": lanes.lanes}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="+")
    args = ap.parse_args(argv)
    for path in args.scenarios:
        print(json.dumps(bounds(path)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
