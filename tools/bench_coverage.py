"""Benchmark the coverage map update and the coverage gradient; prints JSON.

Per robot-map update: one :meth:`SensingTrace.advance` (the sensing on the window) plus one
:meth:`CoverageMap.add` (the time trapezoid and the cap), on the thesis grid (160 × 160 nodes,
0.03125 m) with the thesis sensing radius (0.25 m), along a random walk over the domain; against
the whole-grid reference (:func:`sensing_full` + :func:`update_full`). The gradient is
:func:`coverage_gradient` (windowed) against :func:`coverage_gradient_full`. ``controller_step_us``
is one whole :meth:`CoverageController.step` (map update, one whole-map merge with a peer in
proximity, avoidance/proximity with two peers and two obstacles, gradient, unicycle law).

Usage: ``python tools/bench_coverage.py [--steps N] [--repeats K] [--seed S]``.
Figures are the best of ``K`` repeats of the mean over ``N`` steps, in microseconds.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from testbed.coverage import (
    THESIS_GRID,
    THESIS_OBSTACLES_M,
    CoverageController,
    CoverageMap,
    SensingParams,
    SensingTrace,
    coverage_gradient,
    coverage_gradient_full,
    sensing_full,
    update_full,
)


def _walk(rng: np.random.Generator, steps: int) -> np.ndarray:
    """A random walk of ``steps`` positions (metres) inside the thesis domain, 2 cm steps."""
    pos = np.empty((steps, 2))
    p = np.array([2.5, 2.5])
    for k in range(steps):
        p = np.clip(p + rng.normal(0.0, 0.02, 2), 0.0, 4.96875)
        pos[k] = p
    return pos


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        best = min(best, fn())
    return best


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per repeat (windowed)")
    parser.add_argument("--repeats", type=int, default=5, help="repeats; the best is reported")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random walk")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be >= 1")
    grid = THESIS_GRID
    params = SensingParams()
    c_star = 40.0
    dt = 0.01
    walk = _walk(np.random.default_rng(args.seed), args.steps)
    full_steps = max(1, args.steps // 20)

    def windowed_update() -> float:
        trace = SensingTrace(grid, params)
        cmap = CoverageMap(grid, c_star)
        t0 = time.perf_counter()
        for p in walk:
            cmap.add(trace.advance(p, dt))
        return (time.perf_counter() - t0) / len(walk)

    def full_update() -> float:
        q = np.zeros(grid.shape)
        s_prev = np.zeros(grid.shape)
        t0 = time.perf_counter()
        for p in walk[:full_steps]:
            s_now = sensing_full(grid, p, params)
            q = update_full(q, s_prev, s_now, dt, c_star)
            s_prev = s_now
        return (time.perf_counter() - t0) / full_steps

    # A map with some coverage, so the gradient is not trivially uniform.
    trace = SensingTrace(grid, params)
    cmap = CoverageMap(grid, c_star)
    footprints = []
    for p in walk:
        inc = trace.advance(p, 0.2)
        cmap.add(inc)
        footprints.append(inc.current)

    def windowed_gradient() -> float:
        t0 = time.perf_counter()
        for fp in footprints:
            coverage_gradient(cmap.values, fp, grid, c_star)
        return (time.perf_counter() - t0) / len(footprints)

    def full_gradient() -> float:
        t0 = time.perf_counter()
        for p in walk[:full_steps]:
            coverage_gradient_full(cmap.values, grid, p, params, c_star)
        return (time.perf_counter() - t0) / full_steps

    def controller_step() -> float:
        # One robot of the thesis setup: two peers (with maps to merge) and two obstacles.
        ctl = CoverageController(0)
        peers = {1: CoverageMap(grid, c_star), 2: CoverageMap(grid, c_star)}
        obstacles = dict(enumerate(THESIS_OBSTACLES_M))
        t0 = time.perf_counter()
        for p in walk:
            robots = {1: p + (0.8, 0.1), 2: p + (-0.2, 3.5)}   # 1 within R_hat = 3 m, 2 beyond
            ctl.step((p[0], p[1], 0.3), dt, robots, obstacles, peers)
        return (time.perf_counter() - t0) / len(walk)

    report = {
        "grid": list(grid.shape),
        "spacing_m": grid.spacing_m,
        "sensing_radius_m": params.radius_m,
        "steps": args.steps,
        "repeats": args.repeats,
        "update_windowed_us": round(1e6 * _best(windowed_update, args.repeats), 2),
        "update_full_grid_us": round(1e6 * _best(full_update, args.repeats), 2),
        "gradient_windowed_us": round(1e6 * _best(windowed_gradient, args.repeats), 2),
        "gradient_full_grid_us": round(1e6 * _best(full_gradient, args.repeats), 2),
        "controller_step_us": round(1e6 * _best(controller_step, args.repeats), 2),
        "target_update_us": 100.0,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
    }
    report["update_meets_target"] = report["update_windowed_us"] <= report["target_update_us"]
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
