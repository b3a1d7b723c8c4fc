"""Bare physics speed: simulated seconds per wall-clock second for 3, 10 and 30 robots at
240 Hz and 1 kHz, printed as JSON on stdout.

It uses the runner's own Simulator (same URDF, friction, solver settings and firmware), with
no recording and no agents, so it is the yardstick the full stack is measured against.
Two figures per case: `simulator` (PyBullet + the firmware loop, what a run pays) and
`pybullet_step_only` (stepSimulation alone, constant torques), whose difference is the
firmware's Python cost.

    python tools/bench_physics.py [--sim-seconds 2] [--robots 3 10 30] [--hz 240 1000]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time

from testbed.drive.script import ScriptDrive
from testbed.scenario import validate_scenario
from testbed.sim.simulator import Simulator
from testbed.sim.world import p

CONTROL_HZ = {240: 120, 1000: 100}


def scenario(n_robots: int, hz: int, seconds: float):
    cols = math.ceil(math.sqrt(n_robots))
    spacing = 0.9
    robots = [{"id": f"r{k}", "pose": [0.5 + spacing * (k % cols), 0.5 + spacing * (k // cols), 0.0],
               "script": [[seconds + 1, 0.15, 0.4]]} for k in range(n_robots)]
    size = 1.0 + spacing * cols
    return validate_scenario({"name": f"bench{n_robots}", "duration_s": seconds, "arena": {"size_m": [size, size]},
                              "physics": {"hz": hz, "control_hz": CONTROL_HZ.get(hz, 100)}, "robots": robots,
                              "outputs": {"recording": False, "record_hz": CONTROL_HZ.get(hz, 100)}})


def bench(n_robots: int, hz: int, seconds: float) -> dict:
    scn = scenario(n_robots, hz, seconds)
    sim = Simulator(scn)
    drives = [ScriptDrive(r.script) for r in scn.robots]
    ticks = int(round(seconds * scn.physics.control_hz))
    t0 = time.perf_counter()
    for _ in range(ticks):
        for i, d in enumerate(drives):
            sim.set_command(i, *d.command(sim.t_s))
        sim.step_tick()
    wall = time.perf_counter() - t0
    steps = ticks * sim.substeps
    # Same world, stepping PyBullet alone with the last torques held.
    t1 = time.perf_counter()
    for _ in range(steps):
        p.stepSimulation(physicsClientId=sim.cid)
    wall_bare = time.perf_counter() - t1
    sim.close()
    return {
        "robots": n_robots, "physics_hz": hz, "control_hz": scn.physics.control_hz, "sim_s": seconds,
        "simulator": {"wall_s": round(wall, 4), "sim_s_per_wall_s": round(seconds / wall, 3),
                      "us_per_robot_step": round(wall / steps / n_robots * 1e6, 2)},
        "pybullet_step_only": {"wall_s": round(wall_bare, 4), "sim_s_per_wall_s": round(seconds / wall_bare, 3),
                               "us_per_robot_step": round(wall_bare / steps / n_robots * 1e6, 2)},
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim-seconds", type=float, default=2.0)
    ap.add_argument("--robots", type=int, nargs="+", default=[3, 10, 30])
    ap.add_argument("--hz", type=int, nargs="+", default=[240, 1000])
    args = ap.parse_args(argv)
    results = [bench(n, hz, args.sim_seconds) for hz in args.hz for n in args.robots]
    print(json.dumps({"python": platform.python_version(), "pybullet_api": p.getAPIVersion(),
                      "results": results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
