"""DIR/summary.png: the thesis's five figures of an experiment in one image, for a quick look
without a viewer: trajectories (start o, end x, obstacles), robot-robot distances with the r, R
and R-hat levels, robot-obstacle distances with r and R, the coverage error, the final map. Its
colours are the viewer's (`palette`), on the viewer's dark background."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import palette
from .palette import mpl


def write_summary(path: Path, monitor, scn) -> None:
    # A Figure of its own rather than pyplot: no backend machinery to import, no global state.
    import matplotlib.style
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    t = np.array(monitor.series_t)
    xy = np.array(monitor.series_xy)
    index = {r.id: i for i, r in enumerate(scn.robots)}
    # The viewer's background, so that the viewer's colours read the same here.
    with matplotlib.style.context("dark_background"):
        # Fixed margins, not constrained_layout: laying out 5 panels by their text extents cost
        # more than the rest of a short run.
        fig = Figure(figsize=(25, 5), facecolor=mpl(palette.BACKGROUND))
        ax = fig.subplots(1, 5)
        for a in ax:
            a.set_facecolor(mpl(palette.BACKGROUND))
        fig.subplots_adjust(left=0.035, right=0.985, bottom=0.12, top=0.86, wspace=0.22)
        w, h = scn.arena.size_m
        a = ax[0]
        a.add_patch(Rectangle((0, 0), w, h, fill=False, color="0.6"))
        for o in scn.obstacles:
            a.add_patch(Circle(o.position_m, o.radius_m, color=mpl(palette.OBSTACLE)))
        for i, rid in enumerate(monitor.ids):
            if len(xy):
                c = mpl(palette.robot_color(index[rid]))
                a.plot(xy[:, i, 0], xy[:, i, 1], lw=1, color=c, label=rid)
                a.plot(*xy[0, i], "o", color=c)
                a.plot(*xy[-1, i], "x", color=mpl(palette.shade(palette.robot_color(index[rid]), 1.4)), ms=11, mew=2)
        a.set_aspect("equal"); a.set_title("Trajectories (o start, x end)"); a.legend(fontsize=8)
        a.set_xlabel("x [m]"); a.set_ylabel("y [m]")

        def levels(a, names):
            for name, value, style in (("r", monitor.r, ":"), ("R", monitor.R, "--"), ("R_hat", monitor.R_hat, "-.")):
                if name in names:
                    a.axhline(value, color=mpl(palette.LEVELS[name]), ls=style, lw=1, label=f"{name} = {value:g} m")

        a = ax[1]
        d = np.array(monitor.series_pairs)
        for k, name in enumerate(monitor.pair_names()):
            a.plot(t, d[:, k], lw=1, color=mpl(palette.pair_color(k)), label=name)
        levels(a, ("r", "R", "R_hat")); a.set_title("Robot-robot distance"); a.set_xlabel("t [s]"); a.set_ylabel("m")
        a.legend(fontsize=7)
        a = ax[2]
        d = np.array(monitor.series_obst)
        n_obst = max(1, len(monitor.obstacle_ids))
        for k, name in enumerate(monitor.obstacle_names()):
            c = palette.obstacle_line_color(index[monitor.ids[k // n_obst]], k % n_obst)
            a.plot(t, d[:, k], lw=1, color=mpl(c), label=name)
        if monitor.obstacle_names():
            levels(a, ("r", "R"))
            a.legend(fontsize=7)
        else:
            a.text(0.5, 0.5, "no obstacles", ha="center", va="center", transform=a.transAxes)
        a.set_title("Robot-obstacle distance"); a.set_xlabel("t [s]")
        a = ax[3]
        a.plot(t, monitor.series_e, color=mpl(palette.COVERAGE_ERROR))
        a.axhline(monitor.satisfactory, color=mpl(palette.SATISFACTORY), ls=":", lw=1)
        a.set_yscale("log"); a.set_title("Normalised coverage error"); a.set_xlabel("t [s]")
        a = ax[4]
        g = monitor.grid
        im = a.imshow(monitor.global_map.map.values, origin="lower", cmap="viridis", vmin=0,
                      vmax=monitor.global_map.map.c_star,
                      extent=(g.origin_m[0], g.origin_m[0] + g.spacing_m * (g.n_cols - 1), g.origin_m[1],
                              g.origin_m[1] + g.spacing_m * (g.n_rows - 1)))
        fig.colorbar(im, ax=a, shrink=0.8); a.set_title(f"Coverage at t = {t[-1] if len(t) else 0:.0f} s")
        fig.suptitle(f"{scn.name}: final error {monitor.error:.4f}")
        fig.savefig(path, dpi=80)
