"""Coverage and safety bookkeeping of a whole run, from the true poses (pure: arrays in).

The global map accumulates everyone's sensing (thesis: it is what the error and the figures
use). Alongside it: the normalised coverage error over time and when it first fell below the
satisfactory level, robot-robot and robot-obstacle distances, time spent inside the safety
radius r and the detection radius R, and time with a pair beyond the proximity radius R-hat.
These are the thesis's figures: the error has no preference map (phi = 1) and one set of levels
is used for every pair, whatever per-pair overrides or phi the controllers were given.

Beside them, what the obstacles allow: the nodes no robot can sense without going inside r of
an obstacle (testbed.coverage.reachable), the error floor they make, and the error over the
reachable nodes alone (phi = 1 on them, 0 elsewhere) with when it first fell below the
satisfactory level.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations

import numpy as np

from .grid import Grid
from .maps import GlobalCoverage, WindowedErrors
from .params import SensingParams
from .reachable import error_floor, reachable_nodes


class CoverageMonitor:
    def __init__(self, grid: Grid, c_star: float, robot_ids: Sequence[str], sensing: Sequence[SensingParams],
                 obstacles: dict[str, tuple[float, float]], r_m: float, R_m: float, R_hat_m: float,
                 satisfactory_error: float, series_every: int = 10, error_area_m2: float | None = None):
        self.grid = grid
        self.ids = list(robot_ids)
        self.global_map = GlobalCoverage(grid, c_star, dict(zip(self.ids, sensing)))
        self.obstacle_ids = list(obstacles)
        self.obstacle_xy = np.array([obstacles[k] for k in self.obstacle_ids], dtype=float).reshape(-1, 2)
        self.r, self.R, self.R_hat = r_m, R_m, R_hat_m
        self.satisfactory = satisfactory_error
        sensing_radius = max((p.radius_m for p in sensing), default=0.0)
        self.reachable = (reachable_nodes(grid, self.obstacle_xy, r_m, sensing_radius) if sensing_radius > 0
                          else np.ones(grid.shape, dtype=bool))
        self.error_floor = error_floor(grid, self.reachable, error_area_m2)
        w = grid.weights_m2
        self.reachable_fraction = float(np.sum(w * self.reachable) / np.sum(w))
        # Per tick: the error (phi = 1, the chosen normaliser) and the error over the reachable
        # nodes (grid-normalised); the second is the first when every node is reachable.
        self._weightings = [(w, float(w.sum()) if error_area_m2 is None else float(error_area_m2))]
        self._reach_index = 0
        if self.reachable.any() and (self.error_floor > 0.0 or error_area_m2 is not None):
            w_reach = w * self.reachable
            self._weightings.append((w_reach, float(w_reach.sum())))
            self._reach_index = 1
        self.reachable_error = 1.0
        self._errors = WindowedErrors(self.global_map.map.values, c_star, self._weightings)
        self.t_satisfactory_reachable: float | None = None
        self.pairs = list(combinations(range(len(self.ids)), 2))
        self.t_satisfactory: float | None = None
        self.error = 1.0
        self.time_inside_r = 0.0
        self.time_inside_R = 0.0
        self.time_beyond_R_hat = 0.0
        self.pair_inside_r_after_start = 0.0
        self.series_every = series_every
        self._n = 0
        self.series_t: list[float] = []
        self.series_e: list[float] = []
        self.series_pairs: list[np.ndarray] = []
        self.series_obst: list[np.ndarray] = []
        self.series_xy: list[np.ndarray] = []

    def add(self, t_s: float, xy: np.ndarray, dt_s: float) -> tuple[float, np.ndarray, np.ndarray]:
        """Advance to time t_s with robot positions xy (N, 2); returns (error, pair distances, obstacle distances)."""
        changed = self.global_map.advance({rid: xy[i] for i, rid in enumerate(self.ids)}, dt_s)
        self._errors.update(self.global_map.map.values, changed)
        errors = self._errors.errors()
        self.error = errors[0]
        if self.t_satisfactory is None and self.error < self.satisfactory:
            self.t_satisfactory = t_s
        self.reachable_error = errors[self._reach_index]
        if self.t_satisfactory_reachable is None and self.reachable_error < self.satisfactory:
            self.t_satisfactory_reachable = t_s
        d_pairs = np.array([np.hypot(*(xy[i] - xy[j])) for i, j in self.pairs])
        d_obst = (np.linalg.norm(xy[:, None, :] - self.obstacle_xy[None, :, :], axis=2)
                  if len(self.obstacle_ids) else np.zeros((len(self.ids), 0)))
        if self._n:  # time is accounted per interval, from the second sample on
            if d_pairs.size and d_pairs.min() < self.r or d_obst.size and d_obst.min() < self.r:
                self.time_inside_r += dt_s
            if d_pairs.size and d_pairs.min() < self.R or d_obst.size and d_obst.min() < self.R:
                self.time_inside_R += dt_s
            if d_pairs.size and d_pairs.max() > self.R_hat:
                self.time_beyond_R_hat += dt_s
        if self._n % self.series_every == 0:
            self.series_t.append(t_s)
            self.series_e.append(self.error)
            self.series_pairs.append(d_pairs)
            self.series_obst.append(d_obst.ravel())
            self.series_xy.append(xy.copy())
        self._n += 1
        return self.error, d_pairs, d_obst

    def load_map(self, values: np.ndarray) -> None:
        """Start from coverage ``values`` (``(n_rows, n_cols)``): the map is written through
        here, not in place, because the error is kept per changed window."""
        self.global_map.map.values[...] = values
        self._errors = WindowedErrors(self.global_map.map.values, self.global_map.map.c_star, self._weightings)

    def heat_u8(self) -> np.ndarray:
        """The global map quantised to 8 bits (0 = empty, 255 = C*), rows along y (row 0 at y = 0)."""
        return self.global_map.map.levels_u8()

    def pair_names(self) -> list[str]:
        return [f"{self.ids[i]}-{self.ids[j]}" for i, j in self.pairs]

    def obstacle_names(self) -> list[str]:
        return [f"{rid}-{oid}" for rid in self.ids for oid in self.obstacle_ids]

    def summary(self) -> dict:
        return {
            "final_coverage_error": float(self.error),
            "time_to_satisfactory_s": self.t_satisfactory,
            "satisfactory_error": self.satisfactory,
            "time_inside_r_s": self.time_inside_r,
            "time_inside_R_s": self.time_inside_R,
            "time_pair_beyond_R_hat_s": self.time_beyond_R_hat,
            "reachable_fraction": self.reachable_fraction,
            "error_floor": self.error_floor,
            "final_reachable_error": float(self.reachable_error),
            "time_to_satisfactory_reachable_s": self.t_satisfactory_reachable,
            "levels_m": {"r": self.r, "R": self.R, "R_hat": self.R_hat},
        }
