"""Reproduce the simulation study of Zhou & Roumeliotis (the paper's section VI) with testbed.tracking.

Three parts:

1. Monte-Carlo: setups (a) two identical distance+bearing sensors and (b) three heterogeneous
   sensors, ``--runs`` seeded runs per method (GSR, GBES, GDC, RM). Writes
   ``tracking_mc.json`` (mean trace of the position covariance and RMS position error per time
   step, per setup and method) and ``tracking_mc.png`` into ``--out``.
2. Closing in (Z §VI-C: "the bearing-only sensor closes in"): in setup (b), each sensor's mean
   distance to the true target over time next to the pursuit bound (the closest a sensor can
   get by driving straight at the true target at v_max from the same start). Writes
   ``tracking_closing.json`` and ``tracking_closing.png``.
3. Timing (Table I): CPU time per planning step of every method and per filter update
   (the fusion centre's ``TargetEKF.update`` with every sensor's measurement) for M = 2, 3,
   10, 20, …, 100 and 200 identical distance-and-bearing sensors in setup (a)'s set-up, GBES
   only for M ≤ 3; printed next to the paper's MATLAB numbers (planning only: the paper does
   not time its filter) with the issue's targets, and written to ``tracking_timing.json``, with
   a linear fit of GSR's time against M. CPU time (``time.process_time``), not wall time, so
   that other jobs on the machine weigh less; the repeats are interleaved (every size and
   method once, then again), so that a busy spell falls on all of them. One short episode per
   method runs first, untimed: the compiled kernels load from their cache on first use.

Every part prints the CPU time it took; the whole §VI study is the Monte-Carlo part and the
closing-in part.

Usage::

    python tools/reproduce_tracking.py --out out/tracking            # full: 50 runs
    python tools/reproduce_tracking.py --out out/tracking --quick    # under a minute
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from testbed.tracking import METHODS, SensorModel
from testbed.tracking.simulation import (
    PAPER_THREE_SENSORS,
    PAPER_TWO_SENSORS,
    closing_in,
    monte_carlo,
    run_episode,
)

#: Table I of the paper (MATLAB, 2011 PC), seconds per time step; None where not reported.
PAPER_TABLE_I = {
    2: {"gbes": 0.1539, "gdc": 0.0002489, "gsr": 0.0011, "rm": 0.00007053},
    3: {"gbes": 8.9945, "gdc": 0.0002947, "gsr": 0.0014, "rm": 0.00007106},
    10: {"gbes": None, "gdc": 0.0008, "gsr": 0.0047, "rm": 0.0001263},
    20: {"gbes": None, "gdc": 0.0018, "gsr": 0.0109, "rm": 0.0004553},
    30: {"gbes": None, "gdc": 0.0024, "gsr": 0.0153, "rm": 0.0004853},
    40: {"gbes": None, "gdc": 0.0027, "gsr": 0.0185, "rm": 0.0003653},
    50: {"gbes": None, "gdc": 0.0033, "gsr": 0.0227, "rm": 0.0004121},
    60: {"gbes": None, "gdc": 0.0040, "gsr": 0.0274, "rm": 0.0005056},
    70: {"gbes": None, "gdc": 0.0045, "gsr": 0.0315, "rm": 0.0005477},
    80: {"gbes": None, "gdc": 0.0052, "gsr": 0.0362, "rm": 0.0006736},
    90: {"gbes": None, "gdc": 0.0059, "gsr": 0.0406, "rm": 0.0007331},
    100: {"gbes": None, "gdc": 0.0066, "gsr": 0.0450, "rm": 0.0008845},
}
GBES_MAX_SENSORS = 3


def run_mc(runs: int, seed: int, steps: int | None) -> dict:
    out = {}
    for key, setup in (("a_two_sensors", PAPER_TWO_SENSORS), ("b_three_sensors", PAPER_THREE_SENSORS)):
        if steps is not None:
            setup = replace(setup, steps=steps)
        t0, c0 = time.perf_counter(), time.process_time()
        res = monte_carlo(setup, methods=METHODS, runs=runs, seed=seed)
        elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
        out[key] = {
            "setup": setup.name,
            "runs": runs,
            "seed": seed,
            "dt_s": setup.dt_s,
            "time_s": (np.arange(setup.steps + 1) * setup.dt_s).tolist(),
            "wall_time_s": elapsed,
            "cpu_time_s": cpu,
            "methods": {
                m: {
                    "mean_trace_m2": r["mean_trace"].tolist(),
                    "rms_error_m": r["rms_error"].tolist(),
                    "final_mean_trace_m2": float(r["final_trace"].mean()),
                    "time_averaged_trace_m2": float(r["mean_trace"][1:].mean()),
                    "time_averaged_rms_error_m": float(r["rms_error"][1:].mean()),
                    "mean_plan_time_s": float(r["plan_time_s"].mean()),
                }
                for m, r in res.items()
            },
        }
    return out


def print_mc(mc: dict) -> None:
    for key, block in mc.items():
        print(f"\n{block['setup']} ({block['runs']} runs, {block['cpu_time_s']:.1f} s CPU, "
              f"{block['wall_time_s']:.1f} s wall)")
        print(f"  {'method':6s} {'final tr(P) m²':>15s} {'mean tr(P) m²':>14s} {'mean RMS err m':>15s}")
        for m, r in block["methods"].items():
            print(
                f"  {m:6s} {r['final_mean_trace_m2']:15.3f} {r['time_averaged_trace_m2']:14.3f} "
                f"{r['time_averaged_rms_error_m']:15.3f}"
            )


def plot_mc(mc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(mc), 2, figsize=(11, 4 * len(mc)), squeeze=False)
    for row, block in enumerate(mc.values()):
        t = np.asarray(block["time_s"])
        for m, r in block["methods"].items():
            axes[row, 0].plot(t, r["mean_trace_m2"], label=m.upper())
            axes[row, 1].plot(t, r["rms_error_m"], label=m.upper())
        label = f"({'ab'[row]}) {block['setup']}"
        axes[row, 0].set_title(f"{label}\nmean trace of the position covariance", fontsize=10)
        axes[row, 0].set_ylabel("tr(P_pp) [m²]")
        axes[row, 1].set_title(f"{label}\nRMS position error", fontsize=10)
        axes[row, 1].set_ylabel("‖error‖ RMS [m]")
        for ax in axes[row]:
            ax.set_xlabel("time [s]")
            ax.grid(True, alpha=0.3)
            ax.legend()
        axes[row, 0].set_yscale("log")
    fig.suptitle(f"Zhou & Roumeliotis §VI reproduction, {block['runs']} Monte-Carlo runs")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def print_closing(c: dict) -> None:
    print(f"\nclosing in, setup (b), {c['method']}, mean of {c['runs']} runs: distance to the true target "
          f"(pursuit bound) at steps 0, 25, 50")
    for s in c["sensors"]:
        d, b = s["distance_m"], s["pursuit_m"]
        print(f"  {s['model']:>17}: " + ", ".join(f"{d[k]:.1f} m ({b[k]:.1f})" for k in (0, 25, len(d) - 1)))


def plot_closing(c: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    t = np.array(c["steps"]) * PAPER_THREE_SENSORS.dt_s
    for s, colour in zip(c["sensors"], ("C0", "C1", "C2")):
        ax.plot(t, s["distance_m"], color=colour, label=f"{s['model']} ({c['method']})")
        ax.plot(t, s["pursuit_m"], color=colour, ls="--", lw=1, label=f"{s['model']}: pursuit bound")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance to the true target [m]")
    ax.set_title(f"Setup (b), mean of {c['runs']} runs: who closes in\n(the target moves at 10 m/s, the sensors at most 12 m/s)",
                 fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: The issue's targets (CPU time, s): GSR step at M = 100 (moonshot 5 ms) and 200, filter update at 100.
TARGETS = {"gsr_100": 0.010, "gsr_100_moonshot": 0.005, "gsr_200": 0.025, "update_100": 0.002}


def _stats(samples: list[np.ndarray]) -> dict:
    t = np.concatenate(samples)
    return {"mean_s": float(t.mean()), "median_s": float(np.median(t)), "max_s": float(t.max()),
            "samples": int(t.size)}


def run_timing(sizes: list[int], steps: int, seed: int, repeats: int) -> dict:
    sensor = SensorModel.distance_bearing(2.0, 0.5**0.5)
    setups = {m: replace(PAPER_TWO_SENSORS, sensors=(sensor,) * m, steps=steps, name=f"{m} identical sensors")
              for m in sizes}
    methods = {m: [k for k in METHODS if k != "gbes" or m <= GBES_MAX_SENSORS] for m in sizes}
    for m in (sizes[0], sizes[-1]):
        for method in methods[m]:
            run_episode(replace(setups[m], steps=2), method, seed=seed)  # untimed: load the kernels
    plan: dict[tuple[int, str], list[np.ndarray]] = {}
    update: dict[int, list[np.ndarray]] = {}
    load = [_load_average()]
    for _ in range(repeats):
        for m in sizes:
            for method in methods[m]:
                ep = run_episode(setups[m], method, seed=seed)
                plan.setdefault((m, method), []).append(ep.plan_time_s)
                update.setdefault(m, []).append(ep.update_time_s)  # the same filter whatever plans
    load.append(_load_average())
    rows = {}
    for m in sizes:
        rows[m] = {k: (_stats(plan[(m, k)]) if (m, k) in plan else None) for k in METHODS}
        rows[m]["update"] = _stats(update[m])
    gsr = np.array([[m, rows[m]["gsr"]["median_s"]] for m in sizes])
    fit = None
    if len(sizes) >= 3:
        slope, intercept = np.polyfit(gsr[:, 0], gsr[:, 1], 1)
        pred = slope * gsr[:, 0] + intercept
        ss_res = float(np.sum((gsr[:, 1] - pred) ** 2))
        ss_tot = float(np.sum((gsr[:, 1] - gsr[:, 1].mean()) ** 2))
        fit = {
            "slope_s_per_sensor": float(slope),
            "intercept_s": float(intercept),
            "r_squared": 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0,
        }
    return {
        "clock": "CPU time (time.process_time) per call",
        "steps_per_size": steps,
        "repeats": repeats,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs / "
                   f"Python {platform.python_version()}",
        "load_average_1min": load,
        "rows": {str(m): r for m, r in rows.items()},
        "gsr_linear_fit": fit,
        "paper_table_i": {str(m): v for m, v in PAPER_TABLE_I.items()},
        "targets_s": TARGETS,
    }


def _load_average() -> float | None:
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:  # not on every platform
        return None


def _ms(v: float | None, width: int = 8) -> str:
    return f"{v * 1e3:{width}.3f}" if v is not None else f"{'n/a':>{width}s}"


def print_timing(timing: dict) -> None:
    rows = timing["rows"]
    print(f"\nTable I: CPU ms per call, the median over {timing['repeats']} interleaved repeats of "
          f"{timing['steps_per_size']} steps (the filter update's over every method's episodes); load average "
          f"{timing['load_average_1min']} at start and end")
    order = ("gsr", "gdc", "rm", "gbes")
    head = "  ".join(f"{k.upper():>8s}" for k in order)
    print(f"  {'M':>4s}  {'update':>8s}  {head}  |  paper: {head}")
    for m, row in rows.items():
        ours = "  ".join(_ms(row[k]["median_s"] if row[k] else None) for k in order)
        ref = PAPER_TABLE_I.get(int(m), {})
        theirs = "  ".join(_ms(ref.get(k)) for k in order)
        print(f"  {m:>4s}  {_ms(row['update']['median_s'])}  {ours}  |         {theirs}")
    fit = timing["gsr_linear_fit"]
    if fit is not None:
        print(
            f"  GSR linear fit: {fit['slope_s_per_sensor'] * 1e3:.4f} ms per sensor "
            f"+ {fit['intercept_s'] * 1e3:.3f} ms, R² = {fit['r_squared']:.4f}"
        )
    t = timing["targets_s"]
    checks = [("GSR step, M = 100", "100", "gsr", t["gsr_100"]), ("GSR step, M = 100 (moonshot)", "100", "gsr", t["gsr_100_moonshot"]),
              ("GSR step, M = 200", "200", "gsr", t["gsr_200"]), ("filter update, M = 100", "100", "update", t["update_100"])]
    for label, m, key, limit in checks:
        if m in rows:
            v = rows[m][key]["median_s"]
            print(f"  target {label}: {v * 1e3:.3f} ms (median; mean {rows[m][key]['mean_s'] * 1e3:.3f} ms) "
                  f"<= {limit * 1e3:g} ms: {'met' if v <= limit else 'NOT met'}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--runs", type=int, default=50, help="Monte-Carlo runs per method (50)")
    parser.add_argument("--seed", type=int, default=0, help="base seed (0)")
    parser.add_argument("--timing-steps", type=int, default=20, help="steps per timing episode (20)")
    parser.add_argument("--timing-repeats", type=int, default=3, help="interleaved repeats of the timing study (3)")
    parser.add_argument("--quick", action="store_true", help="5 runs, fewer timing sizes")
    parser.add_argument("--skip-mc", action="store_true", help="only the timing study")
    parser.add_argument("--skip-timing", action="store_true", help="no timing study")
    parser.add_argument("--skip-closing", action="store_true", help="no closing-in study")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.timing_steps < 1 or args.timing_repeats < 1:
        parser.error("--runs, --timing-steps and --timing-repeats must be >= 1")
    runs = min(args.runs, 5) if args.quick else args.runs
    sizes = [2, 3, 10, 20, 50, 100, 200] if args.quick else [2, 3, *range(10, 101, 10), 200]
    timing_steps = min(args.timing_steps, 10) if args.quick else args.timing_steps
    args.out.mkdir(parents=True, exist_ok=True)
    study_cpu = 0.0

    if not args.skip_mc:
        c0 = time.process_time()
        mc = run_mc(runs, args.seed, steps=None)
        study_cpu += time.process_time() - c0
        print_mc(mc)
        (args.out / "tracking_mc.json").write_text(json.dumps(mc, indent=1))
        plot_mc(mc, args.out / "tracking_mc.png")
        print(f"\nwrote {args.out / 'tracking_mc.json'} and {args.out / 'tracking_mc.png'}")
    if not args.skip_closing:
        c0 = time.process_time()
        closing = closing_in(PAPER_THREE_SENSORS, runs, args.seed)
        study_cpu += time.process_time() - c0
        print_closing(closing)
        (args.out / "tracking_closing.json").write_text(json.dumps(closing, indent=1))
        plot_closing(closing, args.out / "tracking_closing.png")
        print(f"\nwrote {args.out / 'tracking_closing.json'} and {args.out / 'tracking_closing.png'}")
    if not (args.skip_mc and args.skip_closing):
        print(f"\n§VI study (Monte-Carlo and closing in, {runs} runs): {study_cpu:.1f} s CPU")
    if not args.skip_timing:
        timing = run_timing(sizes, timing_steps, args.seed, min(args.timing_repeats, 2) if args.quick else args.timing_repeats)
        print_timing(timing)
        (args.out / "tracking_timing.json").write_text(json.dumps(timing, indent=1))
        print(f"\nwrote {args.out / 'tracking_timing.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
