"""Reproduce Table I and Fig. 1 of "multi-step look-ahead planning for EKF SLAM" with testbed.slam.

Table I's set-ups: 3 and 7 beacons (with 3 and 7 turn rates), 50 and 500 steps, three planners:
the circle (no planning), greedy (one step) and the multi-step look-ahead (receding horizon N₀,
shrinking over the last N₀ steps: the paper's §V-D). ``--seeds`` Monte-Carlo runs per cell, with
common random numbers across planners. Writes into ``--out``:

- ``slam_table.json``: the set-up (noise levels, speed, controls: the paper states none of them),
  per cell and planner the final ``tr(P)/M`` (mean, spread, paired difference to greedy), NEES,
  planning time per step and tree statistics, the paper's figure, and whether the paper's ordering
  holds (and, where not, the measured gap and its standard error);
- ``slam_fig1.png``: paths and beacon 3-σ ellipses per planner (like the paper's Fig. 1);
- ``slam_trace.png``: mean ``tr(P)/M`` against the step, per cell and planner;
- ``slam_search.json``: the tree search alone on one state per cell, with and without the bound.

Usage::

    python tools/reproduce_slam.py --out out/slam            # full: 20 seeds per cell, ~11 min on 2 cores
    python tools/reproduce_slam.py --out out/slam --quick    # 3 seeds, shorter horizons: about a minute
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from testbed.slam import plan_sequence
from testbed.slam.simulation import SlamSetup, make_planner, paper_setup, run_episode

#: Table I of the paper: tr(P)/M at the end, per (beacons, steps) and planner.
PAPER_TABLE_I = {
    (3, 50): {"circle": 0.0325, "greedy": 0.0232, "multistep": 0.0225},
    (7, 50): {"circle": 0.0197, "greedy": 0.0210, "multistep": 0.0181},
    (3, 500): {"circle": 0.0047, "greedy": 0.0024, "multistep": 0.0023},
    (7, 500): {"circle": 0.0016, "greedy": 0.0014, "multistep": 0.0013},
}
PLANNERS = ("circle", "greedy", "multistep")
#: Receding horizon N₀ per cell (full run), chosen for run time: 3 controls, 50 steps: 3⁸ = 6561
#: sequences (the bound cuts about two thirds of the tree); 500 steps: 3⁶ = 729; 7 controls:
#: 7³ = 343. The full run takes about 11 minutes on two (shared) cores.
HORIZONS = {(3, 50): 8, (3, 500): 6, (7, 50): 3, (7, 500): 3}
QUICK_HORIZONS = {(3, 50): 6, (3, 500): 3, (7, 50): 3, (7, 500): 2}


def _episode(job: tuple) -> dict:
    """One Monte-Carlo run (in a worker process): the numbers the table needs, and the path."""
    n_beacons, steps, planner_name, horizon, seed, run, keep_path = job
    setup = paper_setup(n_beacons, steps)
    res = run_episode(setup, make_planner(setup, planner_name, horizon), seed=seed, run=run)
    out = {
        "final": float(res.trace_per_state[-1]),
        "trace": res.trace_per_state,
        "nees_mean": float(res.nees.mean()),
        "plan_time_s": res.plan_time_s,
        "nodes": res.nodes_evaluated,
        "pruned": res.subtrees_pruned,
    }
    if keep_path:
        out["true_poses"] = res.true_poses
        out["est_poses"] = res.est_poses
        out["true_beacons_xy"] = res.beacons_xy
        out["beacons_xy"] = res.final.beacons_xy
        out["beacon_covs"] = np.array([res.final.beacon_cov(i) for i in res.final.beacon_ids])
    return out


def run_table(cells, seeds: int, seed: int, horizons: dict, jobs: int) -> dict:
    work = [
        (nb, steps, name, horizons[(nb, steps)] if name == "multistep" else None, seed, r, r == 0)
        for (nb, steps) in cells
        for name in PLANNERS
        for r in range(seeds)
    ]
    # Longest jobs first, so the pool does not wait on one straggler at the end.
    order = sorted(range(len(work)), key=lambda i: -(work[i][1] * (work[i][2] == "multistep") * 10 + work[i][1]))
    results: dict[int, dict] = {}
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=jobs) as pool, tqdm(total=len(work), desc="episodes", file=sys.stderr) as bar:
        futures = {pool.submit(_episode, work[i]): i for i in order}
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            bar.update(1)
    wall = time.perf_counter() - t0
    table = {}
    for nb, steps in cells:
        key = f"{nb}_beacons_{steps}_steps"
        runs = {name: [results[i] for i, w in enumerate(work) if w[:3] == (nb, steps, name)] for name in PLANNERS}
        greedy_final = np.array([r["final"] for r in runs["greedy"]])
        circle_final = np.array([r["final"] for r in runs["circle"]])
        cell = {"beacons": nb, "steps": steps, "seeds": seeds, "planners": {}}
        for name in PLANNERS:
            rs = runs[name]
            final = np.array([r["final"] for r in rs])
            diff = final - greedy_final
            diff_c = final - circle_final
            times = np.concatenate([r["plan_time_s"] for r in rs])
            cell["planners"][name] = {
                "horizon_steps": horizons[(nb, steps)] if name == "multistep" else (1 if name == "greedy" else 0),
                "final_trace_per_state_mean": float(final.mean()),
                "final_trace_per_state_sd": float(final.std(ddof=1)) if seeds > 1 else 0.0,
                "final_trace_per_state_sem": float(final.std(ddof=1) / np.sqrt(seeds)) if seeds > 1 else 0.0,
                "final_trace_per_state_median": float(np.median(final)),
                "final_trace_per_state_quartiles": [float(np.quantile(final, 0.25)), float(np.quantile(final, 0.75))],
                "minus_greedy_mean": float(diff.mean()),
                "minus_greedy_sem": float(diff.std(ddof=1) / np.sqrt(seeds)) if seeds > 1 else 0.0,
                "minus_circle_mean": float(diff_c.mean()),
                "minus_circle_sem": float(diff_c.std(ddof=1) / np.sqrt(seeds)) if seeds > 1 else 0.0,
                "mean_trace_per_state_over_time": np.mean([r["trace"] for r in rs], axis=0).tolist(),
                "nees_mean": float(np.mean([r["nees_mean"] for r in rs])),
                "plan_time_per_step_s": {
                    "mean": float(times.mean()),
                    "median": float(np.median(times)),
                    "max": float(times.max()),
                },
                "nodes_per_step_mean": float(np.mean(np.concatenate([r["nodes"] for r in rs]))),
                "pruned_per_step_mean": float(np.mean(np.concatenate([r["pruned"] for r in rs]))),
                "paper": PAPER_TABLE_I[(nb, steps)][name],
            }
        cell["ordering"] = _ordering(cell["planners"])
        cell["example_run"] = {
            name: {k: np.asarray(v).tolist() for k, v in runs[name][0].items() if k in ("true_poses", "est_poses", "true_beacons_xy", "beacons_xy", "beacon_covs")}
            for name in PLANNERS
        }
        table[key] = cell
    return {"cells": table, "wall_time_s": wall, "jobs": jobs}


def _ordering(p: dict) -> dict:
    """The paper's ordering (multi-step ≤ greedy, multi-step < circle), judged on paired differences.

    The planners of one run share its beacon layout and random numbers, so the run-by-run
    difference is the right thing to average; a difference is *established* when it is beyond
    two standard errors of that mean.
    """
    ms, ci = p["multistep"], p["circle"]
    d_g, se_g = ms["minus_greedy_mean"], ms["minus_greedy_sem"]
    d_c, se_c = ms["minus_circle_mean"], ms["minus_circle_sem"]
    out = {
        "multistep_minus_greedy": d_g,
        "multistep_minus_greedy_sem": se_g,
        "multistep_minus_circle": d_c,
        "multistep_minus_circle_sem": se_c,
        "multistep_le_greedy": bool(d_g <= 0.0),
        "multistep_le_greedy_established": bool(d_g < -2.0 * se_g),
        "multistep_lt_circle": bool(d_c < 0.0),
        "multistep_lt_circle_established": bool(d_c < -2.0 * se_c),
        "greedy_lt_circle": bool(p["greedy"]["final_trace_per_state_mean"] < ci["final_trace_per_state_mean"]),
    }
    notes = []
    for label, d, se in (("greedy", d_g, se_g), ("the circle", d_c, se_c)):
        if d < -2.0 * se:
            notes.append(f"multi-step beats {label} by {-d:.2e} ± {se:.1e}")
        elif d <= 0.0:
            notes.append(f"multi-step ≤ {label} by {-d:.2e} ± {se:.1e} (right sign, within two standard errors)")
        elif d <= 2.0 * se:
            notes.append(f"multi-step is above {label} by {d:.2e} ± {se:.1e}, within noise: the ordering is not shown")
        else:
            notes.append(
                f"multi-step is WORSE than {label} by {d:.2e} ± {se:.1e}: with the receding horizon N₀ "
                "the planner minimises tr(P) N₀ steps ahead, not at the mission's end, and a short "
                "N₀ (all the exact search affords with 7 controls) trades later information for "
                "sooner; the paper's optimality (Lemma 3) is for the shrinking horizon only"
            )
    out["holds"] = bool(d_g <= 0.0 and d_c < 0.0)
    out["established"] = bool(out["multistep_le_greedy_established"] and out["multistep_lt_circle_established"])
    out["notes"] = notes
    return out


def search_study(cells, horizons_by_cell: dict, seed: int) -> dict:
    """The tree search alone on one mid-mission state per cell: nodes and time, bound on and off."""
    out = {}
    for nb, steps in cells:
        setup = paper_setup(nb, steps)
        est = _state_after(setup, seed, 20)
        model = setup.planning_model
        rows = []
        top = horizons_by_cell[(nb, steps)]
        for n in range(1, top + 1):
            row = {"horizon_steps": n, "sequences": len(model.turn_rates_radps) ** n}
            for use_bound in (True, False):
                t0 = time.perf_counter()
                res = plan_sequence(est, model, n, use_bound=use_bound)
                dt = time.perf_counter() - t0
                tag = "bound" if use_bound else "no_bound"
                row[tag] = {"time_s": dt, "nodes_evaluated": res.nodes_evaluated, "subtrees_pruned": res.subtrees_pruned}
                row.setdefault("objective", res.objective)
                row.setdefault("first_control_radps", res.turn_rate_radps)
            row["brute_force_propagations"] = n * row["sequences"]
            rows.append(row)
        out[f"{nb}_beacons_{steps}_steps"] = rows
    return out


def _state_after(setup: SlamSetup, seed: int, steps: int):
    """The estimate after ``steps`` greedy steps of run 0 (a realistic mid-mission state)."""
    from dataclasses import replace

    short = replace(setup, steps=steps)
    return run_episode(short, make_planner(short, "greedy"), seed=seed, run=0).final


def print_setup(setup: dict) -> None:
    print("Set-up (the paper does not state these; chosen here):")
    print(
        f"  T = {setup['dt_s']} s, v = {setup['speed_mps']} m/s; actuator noise σ_v = {setup['sigma_speed_mps']} m/s, "
        f"σ_γ = {setup['sigma_turn_rate_radps']} rad/s"
    )
    print(
        f"  range noise σ_r = {setup['sigma_range_m']} m, bearing noise σ_θ = {setup['sigma_bearing_deg']:.2f}° "
        f"({setup['sigma_bearing_rad']:.4f} rad): near bearing-only"
    )
    print(
        f"  start pose {setup['pose0']}, prior variances {setup['pose_var0']}; circle: γ = "
        f"{setup['circle_turn_rate_radps']:.4f} rad/s (radius {setup['circle_radius_m']} m)"
    )
    print(f"  sensor: all beacons every step, except those closer than {setup['min_range_m']} m (EKF guard)")
    print(f"  beacons: {setup['beacons_xy_m']} (the same layout for every planner of a run)")
    print(f"  controls: |Γ| = 3 or 7 turn rates evenly in [−{setup['max_turn_rate_radps']}, {setup['max_turn_rate_radps']}] rad/s")


def print_table(result: dict) -> None:
    print(f"\nTable I: final tr(P)/M, mean ± standard error over seeds (paper's value in brackets)")
    print(f"  {'cell':22s} {'circle':>24s} {'greedy':>24s} {'multi-step':>24s}   {'ms − greedy':>17s} {'ms − circle':>17s}")
    for key, cell in result["cells"].items():
        p = cell["planners"]
        cols = []
        for name in PLANNERS:
            r = p[name]
            cols.append(f"{r['final_trace_per_state_mean']:.5f}±{r['final_trace_per_state_sem']:.5f} [{r['paper']:.4f}]")
        o = cell["ordering"]
        label = f"{cell['beacons']} beacons, {cell['steps']} steps"
        print(
            f"  {label:22s} {cols[0]:>24s} {cols[1]:>24s} {cols[2]:>24s}   "
            f"{o['multistep_minus_greedy']:+.2e}±{o['multistep_minus_greedy_sem']:.1e} "
            f"{o['multistep_minus_circle']:+.2e}±{o['multistep_minus_circle_sem']:.1e}"
        )
    print("\nPlanning time per step (mean / max, ms) and tree size per decision")
    print(f"  {'cell':22s} {'planner':10s} {'N₀':>3s} {'mean ms':>9s} {'max ms':>9s} {'nodes':>9s} {'pruned':>7s} {'NEES':>6s}")
    for key, cell in result["cells"].items():
        label = f"{cell['beacons']} beacons, {cell['steps']} steps"
        for name in PLANNERS:
            r = cell["planners"][name]
            t = r["plan_time_per_step_s"]
            print(
                f"  {label:22s} {name:10s} {r['horizon_steps']:>3d} {t['mean'] * 1e3:9.2f} {t['max'] * 1e3:9.2f} "
                f"{r['nodes_per_step_mean']:9.1f} {r['pruned_per_step_mean']:7.1f} {r['nees_mean']:6.2f}"
            )
            label = ""
    print("\nOrdering (paper: multi-step ≤ greedy, multi-step < circle), on paired run-by-run differences:")
    for key, cell in result["cells"].items():
        o = cell["ordering"]
        verdict = "holds, beyond 2 standard errors" if o["established"] else ("holds in sign" if o["holds"] else "does NOT hold")
        print(f"  {cell['beacons']} beacons, {cell['steps']} steps: {verdict}; " + "; ".join(o["notes"]))


def print_search(search: dict) -> None:
    print("\nTree search on one state per cell (prefix sharing; bound on / off; brute force = N·|Γ|^N propagations)")
    print(f"  {'cell':22s} {'N':>2s} {'|Γ|^N':>7s} {'nodes bnd':>9s} {'pruned':>6s} {'ms bnd':>8s} {'nodes':>7s} {'ms':>8s} {'brute':>8s}")
    for key, rows in search.items():
        label = key.replace("_", " ")
        for row in rows:
            b, nb = row["bound"], row["no_bound"]
            print(
                f"  {label:22s} {row['horizon_steps']:>2d} {row['sequences']:>7d} {b['nodes_evaluated']:>9d} "
                f"{b['subtrees_pruned']:>6d} {b['time_s'] * 1e3:8.1f} {nb['nodes_evaluated']:>7d} {nb['time_s'] * 1e3:8.1f} "
                f"{row['brute_force_propagations']:>8d}"
            )
            label = ""


def plot_fig1(result: dict, path: Path) -> None:
    # matplotlib is imported here, not at the top: it is slow to import and only the plots need it.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from testbed.recording.slam_summary import draw_path_and_beacons

    cells = list(result["cells"].values())
    fig, axes = plt.subplots(len(cells), 3, figsize=(13, 4.3 * len(cells)), squeeze=False)
    titles = {"circle": "(a) circular path", "greedy": "(b) greedy planning", "multistep": "(c) multi-step (MPC) planning"}
    for row, cell in enumerate(cells):
        for col, name in enumerate(PLANNERS):
            ax = axes[row, col]
            ex = cell["example_run"][name]
            draw_path_and_beacons(ax, ex["true_poses"], ex["est_poses"], ex["true_beacons_xy"], ex["beacons_xy"],
                                  ex["beacon_covs"], legend=row == 0 and col == 0)
            r = cell["planners"][name]
            ax.set_title(
                f"{titles[name]}, {cell['beacons']} beacons, {cell['steps']} steps\n"
                f"final tr(P)/M = {r['final_trace_per_state_mean']:.4f} (mean of {cell['seeds']})",
                fontsize=9,
            )
            ax.set_xlim(-7, 7)
            ax.set_ylim(-7, 7)
    fig.suptitle("Robot path and beacon 3-σ ellipses (ellipses are small; red), run 0 of each cell")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_trace(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = list(result["cells"].values())
    fig, axes = plt.subplots(1, len(cells), figsize=(4.5 * len(cells), 3.8), squeeze=False)
    for ax, cell in zip(axes[0], cells):
        for name in PLANNERS:
            r = cell["planners"][name]
            y = np.asarray(r["mean_trace_per_state_over_time"])
            lab = f"{name} (N₀={r['horizon_steps']})" if name == "multistep" else name
            ax.plot(np.arange(y.size), y, label=lab)
        ax.set_yscale("log")
        ax.set_title(f"{cell['beacons']} beacons, {cell['steps']} steps ({cell['seeds']} seeds)", fontsize=9)
        ax.set_xlabel("step")
        ax.set_ylabel("mean tr(P)/M")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--seeds", type=int, default=None, help="Monte-Carlo runs per cell (20; --quick: 3)")
    parser.add_argument("--seed", type=int, default=0, help="base seed (0)")
    parser.add_argument("--quick", action="store_true", help="3 seeds and shorter horizons: about a minute")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: CPU count, at most 8)")
    args = parser.parse_args(argv)
    seeds = args.seeds if args.seeds is not None else (3 if args.quick else 20)
    if seeds < 1:
        parser.error(f"--seeds must be >= 1, got {seeds}")
    jobs = args.jobs if args.jobs is not None else max(1, min(8, os.cpu_count() or 1))
    if jobs < 1:
        parser.error(f"--jobs must be >= 1, got {jobs}")
    horizons = QUICK_HORIZONS if args.quick else HORIZONS
    cells = [(3, 50), (7, 50), (3, 500), (7, 500)]
    args.out.mkdir(parents=True, exist_ok=True)

    setup = paper_setup(3, 50).describe()
    setup["max_turn_rate_radps"] = paper_setup(3, 50).max_turn_rate_radps
    setup["turn_rates_radps_7"] = list(paper_setup(7, 50).planning_model.turn_rates_radps)
    print_setup(setup)
    print(f"  receding horizons N₀: {', '.join(f'{b} beacons {s} steps: {n}' for (b, s), n in horizons.items())}")
    print(f"  {seeds} seeds per cell, {jobs} worker processes")

    result = run_table(cells, seeds, args.seed, horizons, jobs)
    result.update(
        {
            "setup": setup,
            "horizons": {f"{b}_beacons_{s}_steps": n for (b, s), n in horizons.items()},
            "seeds": seeds,
            "base_seed": args.seed,
            "quick": bool(args.quick),
            "machine": f"{platform.processor() or platform.machine()} / Python {platform.python_version()}",
            "timing_note": f"planning times measured inside {jobs} parallel worker processes",
        }
    )
    print_table(result)
    search = search_study(cells, horizons, args.seed)
    print_search(search)
    (args.out / "slam_table.json").write_text(json.dumps(result, indent=1))
    (args.out / "slam_search.json").write_text(json.dumps(search, indent=1))
    plot_fig1(result, args.out / "slam_fig1.png")
    plot_trace(result, args.out / "slam_trace.png")
    print(f"\nMonte Carlo wall time {result['wall_time_s']:.1f} s")
    print(f"wrote {args.out / 'slam_table.json'}, {args.out / 'slam_search.json'}, {args.out / 'slam_fig1.png'}, {args.out / 'slam_trace.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
