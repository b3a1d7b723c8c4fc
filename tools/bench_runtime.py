"""The full stack against bare physics, measured in one run, as JSON on stdout.

For 3 and 10 robots with waypoint controllers in the thesis arena: the full stack (simulator,
mocap and one agent process per robot over UDP, lockstep, recording on) and bare physics (the
same world stepped by the same Simulator with no processes and no recording). Both are timed
on the same machine within the same run, interleaved (bare, full, bare, full, ...) so that a
noisy neighbour hits both alike; the medians and their ratio are what to compare. Each full
run also gives its start-up: the wall time from the launch to the first tick, every process
spawned, imported and handshaken (metrics.json's `startup_s`).

Each case is also run with the same nodes inside the simulator's process
(`runtime.transport: inprocess`, bit-identical to the UDP run): its real-time factor, start-up
and CPU seconds per simulated second (every process of a run counted), the figure that decides
how many runs a sweep gets through per hour.

`child_nice`: the full stack over UDP for the first robot count with the spawned children at
the simulator's priority (`runtime.child_nice: 0`) and at the default, interleaved, `--repeats`
times each: what their yielding to the simulator buys.

The start-up above is this process's: after the first run it has PyBullet, numba's compiled
firmware and Rerun loaded. What a user's command pays is `fresh_command`: `testbed run` of the
3-robot case for 1 s of sim time in a new Python, each transport, `--repeats` times interleaved:
its start-up to the first tick (metrics.json) and the whole command's wall time.

Then the scaling cases (`--many`, default 30 and 40 robots), one full-stack run each (UDP, then
in-process) after a bare one: whether they start within the default `runtime.startup_timeout_s` and run, their
start-up and real-time factor.

    python tools/bench_runtime.py [--robots 3 10] [--sim-seconds 10] [--repeats 3] [--many 30 40] [--many-seconds 5]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from testbed.runtime.sim_node import RunError, run_distributed
from testbed.scenario import dump_scenario, validate_scenario
from testbed.sim.simulator import Simulator


def scenario(n: int, seconds: float, recording: bool = True, transport: str = "udp", child_nice: int | None = None):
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
                              "outputs": {"recording": recording},
                              "runtime": {"transport": transport, **({} if child_nice is None else {"child_nice": child_nice})}})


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


def _cpu_s() -> float:
    """CPU time of this process and of its children that have ended (a run waits for its own)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def full(scn) -> dict:
    """One full-stack run: its real-time factor, start-up, deadline misses, the CPU it took per
    simulated second, every process of it counted (or its error)."""
    t0, c0 = time.perf_counter(), _cpu_s()
    with tempfile.TemporaryDirectory() as d:
        try:
            m = run_distributed(scn, d, progress=False)
        except RunError as exc:
            return {"error": str(exc)[:300], "whole_run_s": round(time.perf_counter() - t0, 2)}
    return {"error": m["error"], "rtf": m["real_time_factor"], "startup_s": m.get("startup_s", float("nan")),
            "whole_run_s": round(time.perf_counter() - t0, 2), "cpu_s_per_sim_s": (_cpu_s() - c0) / scn.duration_s,
            "deadline_misses": sum(r["agent"]["deadline_misses"] for r in m["robots"].values())}


def fresh(scn) -> dict:
    """A fresh `testbed run` of `scn` (a new Python, nothing imported yet): its start-up to the
    first tick and the whole command's wall time, or its error."""
    with tempfile.TemporaryDirectory() as d:
        path, out = Path(d) / "scenario.yaml", Path(d) / "out"
        path.write_text(dump_scenario(scn))
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "testbed", "run", str(path), "--out", str(out), "--no-progress"],
                           capture_output=True, text=True)
        command_s = time.perf_counter() - t0
        if r.returncode:
            return {"error": (r.stderr or r.stdout)[-300:]}
        m = json.loads((out / "metrics.json").read_text())
    return {"error": m["error"], "startup_s": m["startup_s"], "command_s": command_s}


def _median(runs, key, digits=3):
    ok = [r[key] for r in runs if r["error"] is None]
    return round(statistics.median(ok), digits) if ok else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[3, 10])
    ap.add_argument("--sim-seconds", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--many", type=int, nargs="*", default=[30, 40])
    ap.add_argument("--many-seconds", type=float, default=5.0)
    args = ap.parse_args(argv)
    results = []
    for n in args.robots:
        scn = scenario(n, args.sim_seconds)
        local_scn = scenario(n, args.sim_seconds, transport="inprocess")
        bares, runs, local = [], [], []
        for _ in range(args.repeats):
            bares.append(bare(scn))
            runs.append(full(scn))
            local.append(full(local_scn))
        ok = [r for r in runs if r["error"] is None]
        b = statistics.median(bares)
        f, lf = _median(runs, "rtf"), _median(local, "rtf")
        results.append({"robots": n, "sim_s": args.sim_seconds, "physics_hz": scn.physics.hz,
                        "control_hz": scn.physics.control_hz, "repeats": args.repeats,
                        "bare_physics_rtf": round(b, 3), "full_stack_rtf": f,
                        "ratio": None if f is None else round(f / b, 3),
                        "startup_s": _median(runs, "startup_s", 2),
                        "cpu_s_per_sim_s": _median(runs, "cpu_s_per_sim_s"),
                        # The same nodes in the simulator's process (runtime.transport inprocess).
                        "inprocess_rtf": lf, "inprocess_ratio": None if lf is None else round(lf / b, 3),
                        "inprocess_startup_s": _median(local, "startup_s", 2),
                        "inprocess_cpu_s_per_sim_s": _median(local, "cpu_s_per_sim_s"),
                        "bare_physics_rtf_samples": [round(x, 3) for x in bares],
                        "full_stack_rtf_samples": [round(r["rtf"], 3) for r in ok],
                        "inprocess_rtf_samples": [round(r["rtf"], 3) for r in local if r["error"] is None],
                        "startup_s_samples": [round(r["startup_s"], 2) for r in ok],
                        "deadline_misses": sum(r["deadline_misses"] for r in ok),
                        "errors": [r["error"] for r in runs + local if r["error"] is not None]})
    # runtime.child_nice: the spawned children's priority, 0 (equal to the simulator's) against
    # the default, on the first robot count over UDP, interleaved.
    default_nice = scenario(1, 1.0).runtime.child_nice
    nice_runs = {0: [], default_nice: []}
    for _ in range(args.repeats):
        for value in nice_runs:
            nice_runs[value].append(full(scenario(args.robots[0], args.sim_seconds, child_nice=value)))
    child_nice = [{"robots": args.robots[0], "child_nice": v, "repeats": args.repeats, "full_stack_rtf": _median(rs, "rtf"),
                   "full_stack_rtf_samples": [round(r["rtf"], 3) for r in rs if r["error"] is None],
                   "errors": [r["error"] for r in rs if r["error"] is not None]} for v, rs in nice_runs.items()]
    fresh_runs = {"udp": [], "inprocess": []}
    for _ in range(args.repeats):
        for transport in fresh_runs:
            fresh_runs[transport].append(fresh(scenario(3, 1.0, transport=transport)))
    fresh_command = [{"robots": 3, "transport": t, "sim_s": 1.0, "repeats": args.repeats,
                      "startup_s": _median(rs, "startup_s", 2), "command_s": _median(rs, "command_s", 2),
                      "errors": [r["error"] for r in rs if r["error"] is not None]} for t, rs in fresh_runs.items()]
    many = []
    for n in args.many:
        b = bare(scenario(n, args.many_seconds))
        for transport in ("udp", "inprocess"):
            scn = scenario(n, args.many_seconds, transport=transport)
            r = full(scn)
            many.append({"robots": n, "transport": transport, "sim_s": args.many_seconds,
                         "startup_timeout_s": scn.runtime.startup_timeout_s,
                         "started": r["error"] is None, "bare_physics_rtf": round(b, 3),
                         "full_stack_rtf": round(r["rtf"], 3) if r.get("rtf") else None,
                         "ratio": round(r["rtf"] / b, 3) if r.get("rtf") else None,
                         "startup_s": round(r["startup_s"], 2) if r.get("startup_s") else None,
                         "cpu_s_per_sim_s": round(r["cpu_s_per_sim_s"], 2) if r.get("cpu_s_per_sim_s") else None,
                         "whole_run_s": r["whole_run_s"], "deadline_misses": r.get("deadline_misses"), "error": r["error"]})
    print(json.dumps({"date": time.strftime("%Y-%m-%d", time.gmtime()), "cpus": os.cpu_count(),
                      "load_average_1min": round(os.getloadavg()[0], 2),
                      "results": results, "child_nice": child_nice, "fresh_command": fresh_command, "many_robots": many}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
