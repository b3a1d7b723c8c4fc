"""The time series a run keeps for its expectations: only those the scenario's expectations
name (a 40-robot, 500 s run keeps nothing it does not need), saved to DIR/series.npz."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..tick_loop import Participant


class RunSeries:
    """Named (t [s], value) samples; ``add`` ignores names nobody asked for."""

    def __init__(self, wanted: set[str]):
        self.wanted = set(wanted)
        # (t, value) pairs, each appended in one step: a Ctrl-C (KeyboardInterrupt, raised
        # wherever the run is) can land between two statements, never inside one append, so
        # an interrupted run's series stay whole (two lists once got 219 times and 220 values).
        self._samples: dict[str, list[tuple[float, float]]] = {n: [] for n in self.wanted}

    def wants(self, name: str) -> bool:
        return name in self.wanted

    def add(self, name: str, t_s: float, value: float) -> None:
        if name in self.wanted:
            self._samples[name].append((float(t_s), float(value)))

    def names(self) -> list[str]:
        return sorted(self.wanted)

    def __call__(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], values) of a kept series (empty arrays for one with no samples)."""
        pairs = np.asarray(self._samples.get(name, ()), dtype=float).reshape(-1, 2)
        return pairs[:, 0].copy(), pairs[:, 1].copy()

    def save(self, path: Path) -> None:
        """One pair of arrays per series: ``<name>.t`` and ``<name>.v``."""
        arrays = {}
        for n in sorted(self.wanted):
            t, v = self(n)
            arrays[f"{n}.t"], arrays[f"{n}.v"] = t, v
        np.savez_compressed(path, **arrays)


def load_series(path: Path) -> RunSeries:
    """A run's series.npz, read back."""
    with np.load(path) as z:
        out = RunSeries({k[:-2] for k in z.files})
        for n in out.wanted:
            out._samples[n] = list(zip(z[f"{n}.t"].tolist(), z[f"{n}.v"].tolist()))
    return out


class SeriesMonitor(Participant):
    """The per-robot series of every tick, from the truth (a monitor participant)."""

    def __init__(self, series: RunSeries, robot_ids: list[str], obstacle_xy: np.ndarray):
        self.series, self.ids = series, list(robot_ids)
        self.obstacle_xy = np.asarray(obstacle_xy, dtype=float).reshape(-1, 2)
        fields = ("x_m", "y_m", "speed_mps", "command_v_mps", "command_omega_radps", "nearest_robot_m",
                  "nearest_obstacle_m", "contacts")
        self.contacts = np.zeros(len(self.ids))
        self.index = {rid: i for i, rid in enumerate(self.ids)}
        self.want = {f: [(i, f"series.robots.{rid}.{f}") for i, rid in enumerate(self.ids)
                         if series.wants(f"series.robots.{rid}.{f}")] for f in fields}
        self.want_min = series.wants("series.min_robot_distance_m")
        self.active = self.want_min or any(self.want.values())

    def after_physics(self, st) -> None:
        if not self.active:
            return
        t, xy = st.t_s, st.pose[:, :2]
        values = {"x_m": lambda: st.pose[:, 0], "y_m": lambda: st.pose[:, 1],
                  "speed_mps": lambda: np.hypot(st.velocity[:, 0], st.velocity[:, 1]),
                  "command_v_mps": lambda: st.ref[:, 0], "command_omega_radps": lambda: st.ref[:, 1]}
        if self.want["nearest_robot_m"] or self.want_min:
            d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
            np.fill_diagonal(d, np.inf)
            nearest = d.min(axis=1)
            values["nearest_robot_m"] = lambda: nearest
            if self.want_min:
                self.series.add("series.min_robot_distance_m", t, nearest.min())
        if self.want["contacts"]:
            for c in st.contacts:
                for who in (c.a, c.b):
                    if who in self.index:
                        self.contacts[self.index[who]] += 1
            values["contacts"] = lambda: self.contacts
        if self.want["nearest_obstacle_m"]:
            values["nearest_obstacle_m"] = lambda: np.linalg.norm(
                xy[:, None, :] - self.obstacle_xy[None, :, :], axis=2).min(axis=1)
        for f, wanted in self.want.items():
            if wanted:
                v = values[f]()
                for i, name in wanted:
                    self.series.add(name, t, v[i])
