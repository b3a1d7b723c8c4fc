"""The full stack against bare physics, measured in one run, as JSON on stdout.

For 3 and 10 robots with waypoint controllers in the thesis arena: the full stack (simulator,
mocap and one agent process per robot over UDP, lockstep, recording on) and bare physics (the
same world stepped by the same Simulator with no processes and no recording). Both are timed
on the same machine within the same run; the ratio is what to compare across machines.

    python tools/bench_runtime.py [--robots 3 10] [--sim-seconds 10]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time

from testbed.runtime.sim_node import run_distributed
from testbed.scenario import validate_scenario
from testbed.sim.simulator import Simulator


def scenario(n: int, seconds: float, recording: bool = True):
    cols = math.ceil(math.sqrt(n))
    robots = []
    for k in range(n):
        x, y = 0.7 + 1.2 * (k % cols), 0.7 + 1.2 * (k // cols)
        robots.append({"id": f"r{k}", "pose": [x, y, 0.0], "drive": "agent",
                       "agent": {"controller": "waypoint", "settle_s": 1.0,
                                 "params": {"region": [0.5, 4.5, 0.5, 4.5], "min_step_m": 1.0}}})
    return validate_scenario({"name": f"bench_runtime_{n}", "seed": 1, "duration_s": seconds, "robots": robots,
                              "outputs": {"recording": recording}})


def bare(scn) -> float:
    sim = Simulator(scn)
    ticks = int(round(scn.duration_s * scn.physics.control_hz))
    t0 = time.perf_counter()
    for _ in range(ticks):
        for i in range(sim.n):
            sim.set_command(i, 0.2, 0.3)
        sim.step_tick()
    wall = time.perf_counter() - t0
    sim.close()
    return scn.duration_s / wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[3, 10])
    ap.add_argument("--sim-seconds", type=float, default=10.0)
    args = ap.parse_args(argv)
    results = []
    for n in args.robots:
        scn = scenario(n, args.sim_seconds)
        rtf_bare = bare(scn)
        with tempfile.TemporaryDirectory() as d:
            m = run_distributed(scn, d, progress=False)
        misses = sum(r["agent"]["deadline_misses"] for r in m["robots"].values())
        results.append({"robots": n, "sim_s": args.sim_seconds, "physics_hz": scn.physics.hz,
                        "control_hz": scn.physics.control_hz,
                        "bare_physics_rtf": round(rtf_bare, 3), "full_stack_rtf": round(m["real_time_factor"], 3),
                        "ratio": round(m["real_time_factor"] / rtf_bare, 3), "deadline_misses": misses})
    print(json.dumps({"results": results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
