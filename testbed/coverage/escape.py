"""Past the thesis: leave the equilibrium where coverage stops (opt-in, ``agent.params.escape``).

The thesis's experiments 1-3 end with the domain not covered: the coverage and safety terms
cancel and the local sensing leaves no coverage gradient to pull a robot on (thesis section 5.3).
Hussein and Stipanović's effective coverage, which the thesis's law comes from, switches to a
go-to-an-uncovered-point law when the coverage gradient vanishes, and the thesis's own DSP code
has such a mode for its leader (``SPECIAL_LEADER4``: ``findLeastCovered`` and a go-to-point).

This law watches the robot's own map (merged with its peers' within R-hat). When its covered
part has grown by less than ``stall_gain`` (a fraction of the domain) over the last ``stall_s``
seconds, the robot picks a goal: the nearest node of its map still below ``covered_level`` of
C* and beyond its own sensing radius (what it senses where it stands it covers by standing
there), among the nodes nearer to it than to any peer it knows (its Voronoi cell, so that robots
stuck together go different ways; any such node if its cell holds none), and at least
``clearance_m`` from every obstacle. Until it is within ``arrive_m`` of the goal, the goal's node
is covered, or ``give_up_s`` has passed, the coverage part of the unicycle law is replaced by a
pull of ``speed_mps`` towards the goal. The avoidance and proximity parts are never touched: the
escape changes where a robot wants to go, never what keeps it safe.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .maps import CoverageMap

__all__ = ["EscapeParams", "EscapeLaw"]


@dataclass(frozen=True)
class EscapeParams:
    """See the module docstring. Units: seconds, metres, metres per second; fractions in [0, 1]."""

    stall_s: float = 5.0
    stall_gain: float = 0.002
    covered_level: float = 0.95
    speed_mps: float = 0.1
    arrive_m: float = 0.1
    give_up_s: float = 60.0
    clearance_m: float = 0.5

    def __post_init__(self) -> None:
        for name in ("stall_s", "speed_mps", "arrive_m", "give_up_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"EscapeParams: {name} must be a finite number > 0, got {v!r}")
        for name in ("stall_gain", "covered_level", "clearance_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"EscapeParams: {name} must be a finite number >= 0, got {v!r}")
        if self.covered_level > 1:
            raise ValueError(f"EscapeParams: covered_level is a fraction of C*, at most 1, got {self.covered_level!r}")


class EscapeLaw:
    """The escape of one robot; ``step`` once per control step, with the robot's own map."""

    def __init__(self, params: EscapeParams, obstacles_m: Mapping | None = None, sensing_radius_m: float = 0.0):
        self.params = params
        # What the robot senses from where it stands it covers by standing there: a goal is beyond.
        self.min_goal_m = float(sensing_radius_m) + params.arrive_m
        self.obstacles = np.array([np.asarray(v, dtype=float) for v in (obstacles_m or {}).values()]).reshape(-1, 2)
        self.t_s = 0.0
        self.history: list[tuple[float, float]] = []  # (t, covered fraction) over the last stall_s
        self.goal: NDArray[np.float64] | None = None
        self.goal_since_s = 0.0
        self.escapes = 0

    @staticmethod
    def covered_fraction(cmap: CoverageMap) -> float:
        """The part of the domain covered, area-weighted, each node counted up to C*."""
        g = cmap.grid
        return float(np.sum(g.weights_m2 * cmap.values) / (cmap.c_star * g.area_m2))

    def step(self, dt_s: float, position_m: ArrayLike, coverage_part: NDArray[np.float64], cmap: CoverageMap,
             k_c: float, peers_m: Mapping | None = None) -> NDArray[np.float64]:
        """The coverage part to use this step: ``coverage_part`` (the coverage gradient) itself,
        or, while escaping, ``(speed_mps / k_c)`` along the way to the goal, so that the law's
        ``k^c b^c`` is a pull of ``speed_mps``."""
        p = self.params
        self.t_s += dt_s
        pos = np.asarray(position_m, dtype=float)
        covered = self.covered_fraction(cmap)
        self.history.append((self.t_s, covered))
        while self.history and self.history[0][0] < self.t_s - p.stall_s:
            self.history.pop(0)
        if self.goal is not None and self._done(pos, cmap):
            self.goal = None
            self.history = [(self.t_s, covered)]  # a fresh window: the law gets its chance again
        if self.goal is None:
            t0, c0 = self.history[0]
            if self.t_s - t0 >= p.stall_s - 1e-9 and covered - c0 < p.stall_gain:
                self.goal = self.choose_goal(pos, cmap, peers_m or {})
                self.goal_since_s = self.t_s
                if self.goal is not None:
                    self.escapes += 1
        if self.goal is None:
            return coverage_part
        way = self.goal - pos
        n = math.hypot(way[0], way[1])
        return way / n * (p.speed_mps / k_c) if n > 0 else np.zeros(2)

    def _done(self, pos: NDArray[np.float64], cmap: CoverageMap) -> bool:
        p = self.params
        if math.hypot(*(self.goal - pos)) <= p.arrive_m or self.t_s - self.goal_since_s > p.give_up_s:
            return True
        g = cmap.grid
        col = int(round((self.goal[0] - g.origin_m[0]) / g.spacing_m))
        row = int(round((self.goal[1] - g.origin_m[1]) / g.spacing_m))
        return bool(cmap.values[row, col] >= p.covered_level * cmap.c_star)

    def choose_goal(self, pos: NDArray[np.float64], cmap: CoverageMap, peers_m: Mapping) -> NDArray[np.float64] | None:
        """The nearest uncovered node in this robot's Voronoi cell (any uncovered node if the cell
        has none), clear of the obstacles; None when every node is covered."""
        g = cmap.grid
        xs, ys = np.meshgrid(g.x_m, g.y_m)  # (n_rows, n_cols), as the map
        todo = cmap.values < self.params.covered_level * cmap.c_star
        for o in self.obstacles:
            todo &= np.hypot(xs - o[0], ys - o[1]) >= self.params.clearance_m
        if not todo.any():
            return None
        d_me = np.hypot(xs - pos[0], ys - pos[1])
        todo &= d_me > self.min_goal_m
        if not todo.any():
            return None
        mine = todo.copy()
        for q in peers_m.values():
            q = np.asarray(q, dtype=float)
            mine &= d_me <= np.hypot(xs - q[0], ys - q[1])
        pick = mine if mine.any() else todo
        k = int(np.argmin(np.where(pick, d_me, np.inf)))
        r, c = divmod(k, g.n_cols)
        return np.array([g.x_m[c], g.y_m[r]])
