"""Bare physics speed: simulated seconds per wall-clock second for 3, 10 and 30 robots at
240 Hz and 1 kHz, printed as JSON on stdout.

It uses the runner's own Simulator (same URDF, friction, solver settings and firmware), with
no recording and no agents, so it is the yardstick the full stack is measured against.
Two figures per case: `simulator` (PyBullet + the firmware loop, what a run pays) and
`pybullet_step_only` (stepSimulation alone on the same world), whose difference is our own
cost: the firmware, motors, encoders and gyro and the PyBullet calls that read and drive the
robots. Both are timed in the same process, interleaved (simulator, bare, simulator, bare, ...)
so that a noisy neighbour hits both alike; `ratio` is the median simulator speed over the
median bare speed, by wall clock and by this process's CPU time (on a shared machine the CPU
ratio is the steadier one).

    python tools/bench_physics.py [--sim-seconds 2] [--robots 3 10 30] [--hz 240 1000] [--repeats 3]
    python tools/bench_physics.py --breakdown --hz 1000 --robots 3 10    # where a step's time goes
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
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
               "script": [[1e5, 0.15, 0.4]]} for k in range(n_robots)]
    size = 1.0 + spacing * cols
    return validate_scenario({"name": f"bench{n_robots}", "duration_s": seconds, "arena": {"size_m": [size, size]},
                              "physics": {"hz": hz, "control_hz": CONTROL_HZ.get(hz, 100)}, "robots": robots,
                              "outputs": {"recording": False, "record_hz": CONTROL_HZ.get(hz, 100)}})


def _timed(fn) -> tuple[float, float]:
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def bench(n_robots: int, hz: int, seconds: float, repeats: int) -> dict:
    scn = scenario(n_robots, hz, seconds)
    sim = Simulator(scn)
    drives = [ScriptDrive(r.script) for r in scn.robots]
    ticks = int(round(seconds * scn.physics.control_hz))
    steps = ticks * sim.substeps

    def simulator():
        for _ in range(ticks):
            for i, d in enumerate(drives):
                sim.set_command(i, *d.command(sim.t_s))
            sim.step_tick()

    def bare():
        for _ in range(steps):
            p.stepSimulation(physicsClientId=sim.cid)

    samples = {"simulator": [], "pybullet_step_only": []}
    for _ in range(repeats):
        samples["simulator"].append(_timed(simulator))
        samples["pybullet_step_only"].append(_timed(bare))
    sim.close()
    out = {"robots": n_robots, "physics_hz": hz, "control_hz": scn.physics.control_hz, "sim_s": seconds, "repeats": repeats}
    for name, runs in samples.items():
        wall = statistics.median(w for w, _ in runs)
        cpu = statistics.median(c for _, c in runs)
        out[name] = {"wall_s": round(wall, 4), "sim_s_per_wall_s": round(seconds / wall, 3),
                     "sim_s_per_cpu_s": round(seconds / cpu, 3), "us_per_robot_step": round(wall / steps / n_robots * 1e6, 2),
                     "sim_s_per_wall_s_samples": [round(seconds / w, 3) for w, _ in runs]}
    out["ratio"] = {"wall": round(out["simulator"]["sim_s_per_wall_s"] / out["pybullet_step_only"]["sim_s_per_wall_s"], 3),
                    "cpu": round(out["simulator"]["sim_s_per_cpu_s"] / out["pybullet_step_only"]["sim_s_per_cpu_s"], 3)}
    return out


def breakdown(n_robots: int, hz: int, seconds: float = 2.0) -> dict:
    """Where a physics step of the simulator goes, in microseconds per step: `seconds` of the
    bench world (robots driving) through Simulator.step_tick, with PyBullet's functions and the
    firmware's control (encoders, PI loop and motors of every robot: one compiled call) timed
    where the loop calls them (a timing wrapper each,
    counted in its part; `wrapper_us_per_call` is what one costs, measured on a no-op).
    `read_calls` also holds each tick's velocity read per robot for its pose. `rest` is the
    loop itself and the tick's bookkeeping (poses, contacts, gyro noise), spread over its steps."""
    import testbed.sim.simulator as simulator_module

    scn = scenario(n_robots, hz, seconds)
    sim = Simulator(scn)
    drives = [ScriptDrive(r.script) for r in scn.robots]
    spent: dict[str, float] = {}

    def timed(part, fn):
        def call(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                spent[part] = spent.get(part, 0.0) + time.perf_counter() - t0
        return call

    parts = {"stepSimulation": "pybullet_step", "setJointMotorControlArray": "drive_calls",
             "getJointStates": "read_calls", "getBaseVelocity": "read_calls"}

    class TimedPyBullet:
        def __getattr__(self, name):
            fn = getattr(p, name)
            return timed(parts[name], fn) if name in parts else fn

    ticks = int(round(seconds * scn.physics.control_hz))
    saved = simulator_module.p, sim.fw.control
    simulator_module.p = TimedPyBullet()
    sim.fw.control = timed("firmware_control", saved[1])
    try:
        t0 = time.perf_counter()
        for _ in range(ticks):
            for i, d in enumerate(drives):
                sim.set_command(i, *d.command(sim.t_s))
            sim.step_tick()
        total = time.perf_counter() - t0
    finally:
        simulator_module.p = saved[0]
        del sim.fw.control
    steps = ticks * sim.substeps
    sim.close()
    wrapper_s = _wrapper_cost_s(timed)
    del spent["_noop"]
    out = {"robots": n_robots, "physics_hz": hz, "step_us": round(total / steps * 1e6, 1),
           "wrapper_us_per_call": round(wrapper_s * 1e6, 2)}
    out.update({f"{k}_us": round(v / steps * 1e6, 1) for k, v in spent.items()})
    out["rest_us"] = round((total - sum(spent.values())) / steps * 1e6, 1)
    return out


def _wrapper_cost_s(timed, calls: int = 200_000) -> float:
    """What `timed` adds to one call, on a function that does nothing."""
    def noop():
        return None
    wrapped = timed("_noop", noop)
    t0 = time.perf_counter()
    for _ in range(calls):
        noop()
    bare = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(calls):
        wrapped()
    return max(0.0, (time.perf_counter() - t0 - bare) / calls)


def machine() -> str:
    """The CPU, as the kernel names it (the figures mean little without it)."""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return f"{platform.machine()}, {line.split(':', 1)[1].strip()}"
    except OSError:
        pass
    return platform.machine() or platform.processor() or "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim-seconds", type=float, default=2.0)
    ap.add_argument("--robots", type=int, nargs="+", default=[3, 10, 30])
    ap.add_argument("--hz", type=int, nargs="+", default=[240, 1000])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--breakdown", action="store_true",
                    help="instead: where a physics step's time goes (microseconds per step, by part)")
    args = ap.parse_args(argv)
    if args.breakdown:
        key, results = "breakdown", [breakdown(n, hz) for hz in args.hz for n in args.robots]
    else:
        key, results = "results", [bench(n, hz, args.sim_seconds, args.repeats) for hz in args.hz for n in args.robots]
    print(json.dumps({"date": time.strftime("%Y-%m-%d", time.gmtime()), "machine": machine(),
                      "python": platform.python_version(), "pybullet_api": p.getAPIVersion(), "cpus": os.cpu_count(),
                      "load_average_1min": round(os.getloadavg()[0], 2), key: results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
