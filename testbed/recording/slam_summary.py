"""The SLAM figures: the path and beacon 3-sigma ellipses like the paper's Fig. 1 (shared with
tools/reproduce_slam.py), and a run's DIR/summary.png (that panel, tr(P)/M over time, errors), in
the viewer's colours (`palette`); summary.png on the viewer's dark background."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import palette
from .palette import mpl

_CIRCLE = np.stack([np.cos(np.linspace(0.0, 2.0 * np.pi, 80)), np.sin(np.linspace(0.0, 2.0 * np.pi, 80))])


def draw_path_and_beacons(ax, true_poses, est_poses, true_beacons, est_beacons, beacon_covs, dead_reckoning=None,
                          legend: bool = True, path_color=None) -> None:
    """One panel of Fig. 1: true path (solid, `path_color`: the robot's, default the first
    robot's), estimated path (dashed), true beacons (stars), the estimated beacons' 3-sigma
    ellipses; optionally the dead-reckoning path (dotted). The viewer's colours (`palette`)."""
    truth, est = np.asarray(true_poses), np.asarray(est_poses)
    path_color = mpl(palette.robot_color(0) if path_color is None else path_color)
    ax.plot(truth[:, 0], truth[:, 1], "-", lw=1.0, color=path_color, label="true path")
    ax.plot(est[:, 0], est[:, 1], "--", lw=0.8, color=mpl(palette.ESTIMATE), label="estimated")
    if dead_reckoning is not None:
        dr = np.asarray(dead_reckoning)
        ax.plot(dr[:, 0], dr[:, 1], ":", lw=0.8, color=mpl(palette.DEAD_RECKONING), label="dead reckoning")
    tb = np.asarray(true_beacons).reshape(-1, 2)
    # A dark edge: gold alone is faint on a white page.
    ax.plot(tb[:, 0], tb[:, 1], "*", color=mpl(palette.BEACON), mec="0.2", mew=0.6, ms=9, label="beacons")
    for b, cov in zip(np.asarray(est_beacons).reshape(-1, 2), np.asarray(beacon_covs).reshape(-1, 2, 2)):
        w, v = np.linalg.eigh(cov)
        ell = b[:, None] + 3.0 * (v @ np.diag(np.sqrt(np.maximum(w, 0.0))) @ _CIRCLE)
        ax.plot(ell[0], ell[1], "-", color=mpl(palette.ESTIMATE), lw=1.0)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if legend:
        ax.legend(fontsize=7, loc="upper left")


def write_slam_summary(path: Path, score, true_path: np.ndarray, scn) -> None:
    """summary.png of a full-stack SLAM run: ``score`` a ``testbed.slam.scoring.SlamScore``,
    ``true_path`` (T, 3) the robot's true poses sampled over the run."""
    # matplotlib is imported here: it is slow to import and only the end of a run needs it.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = score.summary()
    ids, mean, cov = score.final
    m = len(ids)
    covs = np.array([cov[3 + 2 * k:5 + 2 * k, 3 + 2 * k:5 + 2 * k] for k in range(m)]).reshape(-1, 2, 2)
    with plt.style.context("dark_background"):
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), facecolor=mpl(palette.BACKGROUND))
        for ax in axes:
            ax.set_facecolor(mpl(palette.BACKGROUND))
        ax = axes[0]
        draw_path_and_beacons(ax, true_path if len(true_path) else np.array(score.true_poses), np.array(score.est_poses),
                              score.beacons, mean[3:].reshape(-1, 2), covs, np.array(score.dr_poses),
                              path_color=palette.robot_color(scn.slam_index))
        w, h = scn.arena.size_m
        ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], "-", color="0.7", lw=0.8)
        ax.set_xlim(-0.3, w + 0.3)
        ax.set_ylim(-0.3, h + 0.3)
        ax.set_title(f"{scn.slam.planner}: path and beacon 3-sigma ellipses\n"
                     f"final tr(P)/M = {s['final_trace_per_state']:.5f} after {s['steps']} steps", fontsize=9)
        t = score.series("t_s")
        ax = axes[1]
        ax.semilogy(t, score.series("trace_per_state"), "-", color=mpl(palette.ESTIMATE), label="tr(P)/M")
        ax.semilogy(t, score.series("objective"), ".", ms=3, color=mpl(palette.PLANNED), label="plan's prediction (horizon end)")
        ax.set_xlabel("sim time [s]")
        ax.set_ylabel("tr(P)/M")
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize=8)
        ax.set_title(f"uncertainty; mean NEES / M = {s['nees_per_state_mean']:.2f}", fontsize=9)
        ax = axes[2]
        ax.plot(t, score.series("robot_error_m"), "-", color=mpl(palette.ESTIMATE), label="robot, SLAM")
        ax.plot(t, score.series("dead_reckoning_error_m"), ":", color=mpl(palette.DEAD_RECKONING), label="robot, dead reckoning")
        ax.plot(t, score.series("beacon_rms_error_m"), "-", color=mpl(palette.BEACON), label="beacons (RMS)")
        ax.set_xlabel("sim time [s]")
        ax.set_ylabel("error [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"errors against the truth: robot RMS {s['robot_rms_error_m']:.3f} m "
                     f"(dead reckoning {s['dead_reckoning_rms_error_m']:.3f} m)", fontsize=9)
        fig.suptitle(f"{scn.name} (seed {scn.seed}): active EKF-SLAM on the full stack, {len(score.beacons)} beacons")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
