"""How fast a Robotarium script runs on the testbed with sim_in_real_time=False.

A script of N robots driving to goal points and back (a unicycle controller in numpy, as the
Robotarium's examples have), for S seconds of simulated time, through the same
``testbed.robotarium.Robotarium`` a script gets. Prints JSON: per robot count, simulated seconds
per wall second (the real-time factor; the issue's target is >= 3 for 6 robots), the wall time
per step and how much of it the physics step takes, the run's own recording included.

    python tools/bench_robotarium.py [--robots 6 12] [--seconds 30] [--repeats 2]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def one_run(n: int, seconds: float, out: Path, recording: bool) -> dict:
    from testbed.robotarium import api
    from testbed.robotarium.session import Options
    from testbed.scenario.loader import Override
    overrides = [] if recording else [Override("outputs.recording=false", "bench")]
    api.OPTIONS = Options(out=out, seed=1, realtime=False, overrides=overrides, name="bench_robotarium")
    xs = np.linspace(-1.2, 1.2, n)
    initial = np.vstack([xs, np.where(np.arange(n) % 2, 0.6, -0.6), np.zeros(n)])
    goals = np.vstack([xs[::-1], -initial[1]])
    r = api.Robotarium(number_of_robots=n, initial_conditions=initial, sim_in_real_time=False)
    steps = int(round(seconds / r.TIME_STEP))
    physics = 0.0
    step_tick = r._session.run.sim.step_tick

    def timed_step_tick():
        nonlocal physics
        t = time.perf_counter()
        st = step_tick()
        physics += time.perf_counter() - t
        return st

    r._session.run.sim.step_tick = timed_step_tick
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps):
        x = r.get_poses()
        target = goals if (k * r.TIME_STEP) % 20 < 10 else initial[:2]
        d = target - x[:2]
        err = np.arctan2(np.sin(np.arctan2(d[1], d[0]) - x[2]), np.cos(np.arctan2(d[1], d[0]) - x[2]))
        dxu = np.vstack([np.minimum(np.hypot(*d), 0.15) * np.cos(err), 2.5 * err])
        r.set_velocities(np.arange(n), dxu)
        r.step()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    r._finish(None, False)
    sim_s = steps * r.TIME_STEP
    return {"robots": n, "steps": steps, "sim_s": round(sim_s, 3), "wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
            "real_time_factor": round(sim_s / wall, 2), "ms_per_step": round(1e3 * wall / steps, 3),
            "physics_ms_per_step": round(1e3 * physics / steps, 3), "recording": recording}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[6, 12])
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for rep in range(args.repeats):
            for n in args.robots:
                for rec in (True, False):
                    rows.append({"repeat": rep, **one_run(n, args.seconds, Path(d) / f"r{rep}-{n}-{rec}", rec)})
    best = {}
    for r in rows:
        key = f"{r['robots']} robots, recording {'on' if r['recording'] else 'off'}"
        best[key] = max(best.get(key, 0.0), r["real_time_factor"])
    print(json.dumps({"runs": rows, "best_real_time_factor": best,
                      "machine": {"python": platform.python_version(), "cpus": __import__("os").cpu_count(),
                                  "processor": platform.processor() or platform.machine()}}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
