"""The full stack against bare physics, measured in one run, as JSON on stdout.

For 3 and 10 robots with waypoint controllers in the thesis arena: the full stack (simulator,
mocap and one agent process per robot over UDP, lockstep, recording on) and bare physics (the
same world stepped by the same Simulator with no processes and no recording). Both are timed
on the same machine within the same run, interleaved (bare, full, bare, full, ...) so that a
noisy neighbour hits both alike; the medians and their ratio are what to compare.

    python tools/bench_runtime.py [--robots 3 10] [--sim-seconds 10] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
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
    size = max(5.0, 1.4 + 1.2 * (cols - 1))
    return validate_scenario({"name": f"bench_runtime_{n}", "seed": 1, "duration_s": seconds, "robots": robots,
                              "arena": {"size_m": [size, size]},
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
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    results = []
    for n in args.robots:
        scn = scenario(n, args.sim_seconds)
        bares, fulls, misses = [], [], 0
        for _ in range(args.repeats):
            bares.append(bare(scn))
            with tempfile.TemporaryDirectory() as d:
                m = run_distributed(scn, d, progress=False)
            fulls.append(m["real_time_factor"])
            misses += sum(r["agent"]["deadline_misses"] for r in m["robots"].values())
        b, f = statistics.median(bares), statistics.median(fulls)
        results.append({"robots": n, "sim_s": args.sim_seconds, "physics_hz": scn.physics.hz,
                        "control_hz": scn.physics.control_hz, "repeats": args.repeats,
                        "bare_physics_rtf": round(b, 3), "full_stack_rtf": round(f, 3), "ratio": round(f / b, 3),
                        "bare_physics_rtf_samples": [round(x, 3) for x in bares],
                        "full_stack_rtf_samples": [round(x, 3) for x in fulls], "deadline_misses": misses})
    print(json.dumps({"results": results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
