"""What any controller could reach on a coverage scenario, from its set-up alone, as JSON: the
error floor the obstacles' safety discs make (nodes no robot can sense without going inside r),
the dose bound (the least time to e < the satisfactory error for these robots' sensing), and the
best sweep of straight lanes (no turns, no safety terms).

    python tools/coverage_bounds.py scenarios/thesis/exp1.yaml [more scenarios]
"""

from __future__ import annotations

import argparse
import json
import sys

from testbed.control.coverage import DEFAULTS
from testbed.coverage.bounds import best_lanes, dose_bound_s
from testbed.coverage.params import SensingParams
from testbed.coverage.reachable import error_floor, reachable_nodes
from testbed.runtime.config import coverage_grid
from testbed.scenario import load_scenario


def bounds(path: str) -> dict:
    scn = load_scenario(path)
    grid = coverage_grid(scn)
    c_star, target = scn.coverage.c_star, scn.coverage.satisfactory_error
    coverers = [r for r in scn.robots if r.agent.controller == "coverage"] or list(scn.robots)
    p = {**DEFAULTS, **coverers[0].agent.params}
    sensing = [SensingParams(r.sensing.peak, r.sensing.radius_m) for r in scn.robots]
    reach = reachable_nodes(grid, [o.position_m for o in scn.obstacles], float(p["r_m"]),
                            max(s.radius_m for s in sensing))
    same = all(s == sensing[0] for s in sensing)
    out = {"scenario": scn.name, "robots": len(sensing), "c_star": c_star, "satisfactory_error": target,
           "keep_out_r_m": float(p["r_m"]), "unreachable_nodes": int((~reach).sum()),
           "error_floor": round(error_floor(grid, reach), 5)}
    if same:  # the sweep bounds assume one sensing function for every robot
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
