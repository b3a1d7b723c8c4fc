"""Run metrics, accumulated tick by tick from the simulator's state (pure: arrays in, dict out)."""

from __future__ import annotations

import numpy as np


class RunMetrics:
    """Per-robot distance, peak speed, time at the torque limit, contacts and closest approaches.

    Distances between robots and to obstacles are centre-to-centre in the plane, the quantity
    the thesis's avoidance and proximity objectives use (d_ij = x_i - x_j); obstacle clearance
    subtracts nothing, so compare it with the scenario's radii.
    """

    def __init__(self, robot_ids: list[str], obstacle_ids: list[str], obstacle_xy: np.ndarray,
                 arena_size_m: tuple[float, float] = (np.inf, np.inf), dt_s: float = 0.01):
        n = len(robot_ids)
        # Outside the arena: the coverage map has no nodes there and a real lab has walls.
        self.arena = np.asarray(arena_size_m, dtype=float)
        self.dt_s = float(dt_s)
        self.time_outside = np.zeros(n)
        self.max_excursion = np.zeros(n)
        self.ids = list(robot_ids)
        self.obstacle_ids = list(obstacle_ids)
        self.obstacle_xy = np.asarray(obstacle_xy, dtype=float).reshape(-1, 2)
        self.distance = np.zeros(n)
        self.peak_speed = np.zeros(n)
        self.speed = np.zeros(n)
        self.limit_sum = np.zeros(n)
        self.ticks = 0
        self.min_robot = np.full(n, np.inf)
        self.min_robot_at = [None] * n
        self.min_obstacle = np.full(n, np.inf)
        self.min_obstacle_at = [None] * n
        self.contacts: list[dict] = []
        self.watchdog_trips = np.zeros(n, dtype=int)
        self._prev_xy: np.ndarray | None = None
        # A robot that was never commanded is stopped, not tripped: count transitions only.
        self._tripped = np.ones(n, dtype=bool)

    def add(self, st) -> None:
        """Account for one TickState."""
        xy = st.pose[:, :2]
        if self._prev_xy is not None:
            self.distance += np.linalg.norm(xy - self._prev_xy, axis=1)
        self._prev_xy = xy.copy()
        self.speed = np.linalg.norm(st.velocity[:, :2], axis=1)
        self.peak_speed = np.maximum(self.peak_speed, self.speed)
        self.limit_sum += st.at_limit_frac
        self.ticks += 1
        # How far the centre is outside the arena rectangle (0 inside).
        out = np.hypot(np.maximum(0.0, np.maximum(-xy[:, 0], xy[:, 0] - self.arena[0])),
                       np.maximum(0.0, np.maximum(-xy[:, 1], xy[:, 1] - self.arena[1])))
        self.time_outside += (out > 0) * self.dt_s
        self.max_excursion = np.maximum(self.max_excursion, out)
        self.watchdog_trips += st.watchdog_tripped & ~self._tripped
        self._tripped = st.watchdog_tripped.copy()
        n = len(self.ids)
        if n > 1:
            d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
            np.fill_diagonal(d, np.inf)
            self._update_min(self.min_robot, self.min_robot_at, d, self.ids, st.t_s)
        if len(self.obstacle_ids):
            d = np.linalg.norm(xy[:, None, :] - self.obstacle_xy[None, :, :], axis=2)
            self._update_min(self.min_obstacle, self.min_obstacle_at, d, self.obstacle_ids, st.t_s)
        for c in st.contacts:
            self.contacts.append({"t_s": round(c.t_s, 6), "a": c.a, "b": c.b, "kind": c.kind})

    @staticmethod
    def _update_min(best, best_at, d, other_ids, t_s):
        j = np.argmin(d, axis=1)
        m = d[np.arange(d.shape[0]), j]
        better = m < best
        for i in np.flatnonzero(better):
            best[i] = m[i]
            best_at[i] = {"other": other_ids[j[i]], "t_s": round(t_s, 6)}

    def summary(self) -> dict:
        """Per-robot figures as plain JSON-ready data."""
        robots = {}
        for i, rid in enumerate(self.ids):
            robots[rid] = {
                "distance_travelled_m": float(self.distance[i]),
                "peak_speed_mps": float(self.peak_speed[i]),
                "final_speed_mps": float(self.speed[i]),
                "torque_limit_fraction": float(self.limit_sum[i] / max(self.ticks, 1)),
                "watchdog_trips": int(self.watchdog_trips[i]),
                "time_outside_arena_s": float(self.time_outside[i]),
                "max_outside_arena_m": float(self.max_excursion[i]),
                "contacts": [c for c in self.contacts if rid in (c["a"], c["b"])],
                "min_distance_to_robot_m": _finite(self.min_robot[i]),
                "min_distance_to_robot_at": self.min_robot_at[i],
                "min_distance_to_obstacle_m": _finite(self.min_obstacle[i]),
                "min_distance_to_obstacle_at": self.min_obstacle_at[i],
            }
        return {"robots": robots, "contact_events": list(self.contacts)}


def _finite(x: float):
    return float(x) if np.isfinite(x) else None
