"""DIR/summary.png of a tracking run, for a quick look without a viewer (the paper's section VII
figures): the target's true path and the estimates with the last 3-sigma ellipse, the sensors'
paths, the estimation error, each axis's standard deviation, and the sensor-target distances
against rho. Its colours are the viewer's (`palette`), on the viewer's dark background."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import palette
from .palette import mpl


def write_tracking_summary(path: Path, metrics, rho: dict[str, float], title: str, robot_ids: Sequence[str],
                           target_id: str) -> None:
    """metrics: a TrackingMetrics with its sensors' true positions at the estimate times;
    robot_ids: the scenario's robots in order (a robot's colour is that of its index)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    color = {rid: mpl(palette.robot_color(i)) for i, rid in enumerate(robot_ids)}
    est_c = mpl(palette.ESTIMATE)
    t = np.array(metrics.t)
    est, truth = np.array(metrics.est_xy), np.array(metrics.truth_xy)
    paths = np.array(metrics.sensor_xy)
    sensor_paths = {rid: paths[:, k] for k, rid in enumerate(metrics.sensor_ids)}
    with plt.style.context("dark_background"):
        fig, ax = plt.subplots(1, 4, figsize=(20, 5), constrained_layout=True, facecolor=mpl(palette.BACKGROUND))
        for a in ax:
            a.set_facecolor(mpl(palette.BACKGROUND))
        a = ax[0]
        a.plot(truth[:, 0], truth[:, 1], "-", color=color[target_id], lw=1.5, label=f"{target_id} (truth)")
        a.plot(est[:, 0], est[:, 1], ".", color=est_c, ms=4, label="estimate")
        vals, vecs = np.linalg.eigh(metrics.P_pp[-1])
        ang = np.linspace(0, 2 * np.pi, 100)
        ell = est[-1][:, None] + vecs @ (3 * np.sqrt(np.maximum(vals, 0))[:, None] * np.vstack([np.cos(ang), np.sin(ang)]))
        a.plot(ell[0], ell[1], "-", color=est_c, lw=1, label="3-sigma (last)")
        for rid, xy in sensor_paths.items():
            a.plot(xy[:, 0], xy[:, 1], lw=1, color=color[rid], label=rid)
            a.plot(*xy[0], "o", color=color[rid])
            a.plot(*xy[-1], "x", color=color[rid], ms=9)
        a.set_aspect("equal"); a.set_title("Paths (o start, x end)"); a.legend(fontsize=8)
        a.set_xlabel("x [m]"); a.set_ylabel("y [m]")
        a = ax[1]
        a.plot(t, metrics.errors, color=est_c)
        a.set_title("Estimation error [m]"); a.set_xlabel("t [s]")
        a = ax[2]
        sig = metrics.sigmas
        a.plot(t, sig[:, 0], color=mpl(palette.shade(palette.ESTIMATE, 1.4)), label="sigma x")
        a.plot(t, sig[:, 1], color=mpl(palette.shade(palette.ESTIMATE, 0.6)), label="sigma y")
        a.set_title("Standard deviation [m]"); a.set_xlabel("t [s]"); a.legend(fontsize=8)
        a = ax[3]
        for rid, xy in sensor_paths.items():
            a.plot(t, np.hypot(*(xy - truth).T), color=color[rid], label=rid)
        for rid, r in rho.items():
            a.axhline(r, color=mpl(palette.REFERENCE), ls=":", lw=1)
        a.set_title("Sensor-target distance [m] (rho dotted)"); a.set_xlabel("t [s]"); a.legend(fontsize=8)
        fig.suptitle(title)
        fig.savefig(path, dpi=80)
        plt.close(fig)
