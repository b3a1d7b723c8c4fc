"""summary.png: each chosen metric against the varied parameter, every seed shown with the
mean and standard deviation over seeds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .tables import MEASURED, RunRow

MAX_PANELS = 12  # every scalar of a metrics.json is hundreds: the figure shows the first dozen


def plot_summary(path: Path, rows: list[RunRow], points: list[dict], metrics: list[str], title: str) -> list[str]:
    """Write the figure; return the metrics it shows (numeric ones, at most MAX_PANELS)."""
    import matplotlib  # here, not at import: the sweep command starts fast without it
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    measured = [r for r in rows if r.status in MEASURED]
    shown = [m for m in metrics if any(_num(r.metrics.get(m)) for r in measured)][:MAX_PANELS]
    if not shown:
        return []
    x_param, groups = _axes(points)
    cols = min(3, len(shown))
    n_rows = -(-len(shown) // cols)
    fig, axes = plt.subplots(n_rows, cols, figsize=(5.5 * cols, 3.8 * n_rows), squeeze=False, constrained_layout=True)
    for ax, metric in zip(axes.flat, shown):
        for label, idx in groups.items():
            xs, means, sds = [], [], []
            for i in idx:
                vals = [r.metrics[metric] for r in measured if r.point == i and _num(r.metrics.get(metric))]
                if not vals:
                    continue
                x = points[i][x_param] if x_param else i
                ax.plot([x] * len(vals), vals, ".", color="0.6", ms=4)
                xs.append(x)
                means.append(float(np.mean(vals)))
                sds.append(float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0)
            if xs:
                # Points of a categorical parameter are not joined: no order lies between them.
                ax.errorbar(xs, means, yerr=sds, marker="o", capsize=3, label=label or None,
                            linestyle="-" if x_param else "none")
        ax.set_title(metric, fontsize=9)
        names = list(points[0]) if points else []
        ax.set_xlabel(x_param or (names[0] if len(names) == 1 else "point"))
        if not x_param:
            ax.set_xticks(range(len(points)), [_short(p) for p in points], rotation=60, ha="right", fontsize=7)
        if len(groups) > 1:
            ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(shown):]:
        ax.axis("off")
    fig.suptitle(f"{title}: mean ± sd over seeds (grey: each seed)")
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return shown


def _axes(points: list[dict]) -> tuple[str | None, dict[str, list[int]]]:
    """The x parameter (the one numeric parameter besides `scenario`, if there is exactly one)
    and the lines: one per scenario."""
    names = [k for k in (points[0] if points else {}) if k != "scenario"]
    numeric = [k for k in names if all(_num(p.get(k)) for p in points)]
    x = numeric[0] if len(names) == 1 and numeric else None
    groups: dict[str, list[int]] = {}
    for i, p in enumerate(points):
        groups.setdefault(str(p.get("scenario", "")) if x else "", []).append(i)
    return x, groups


def _short(params: dict) -> str:
    return ", ".join(f"{k.rsplit('.', 1)[-1]}={v:.3g}" if isinstance(v, float) else f"{k.rsplit('.', 1)[-1]}={v}"
                     for k, v in params.items()) or "base"


def _num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
