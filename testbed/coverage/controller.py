"""One robot's safe coverage controller as a pure object (no sockets, no simulator).

Each :meth:`CoverageController.step`:

1. integrates the robot's own sensing into its own map (trapezoid in time, windowed);
2. merges, cell-wise by maximum, the maps of the peers given in ``peer_maps`` whose position is
   within the pair's proximity radius ``R̂_ij`` (thesis §5.2; the DSP code's ``D_temp <= D_PROX``);
3. computes ``∇v_i`` (avoidance/proximity, δ-norm) and the coverage gradient ``a_i`` on the merged
   map;
4. returns the unicycle command (T 17), (T 20).

With ``map_sharing`` :attr:`~testbed.coverage.params.MapSharing.DSP_CHAIN` step 2 follows the DSP
code instead: after the gradient (on the map before this step's merge), every pair of robots
among this one and its peers, in sorted-id order, whose distance is within proximity (``R̂_ij``
towards this robot, the default ``R̂`` between two peers: the code's one ``D_PROX``) merges both
ways, in place: the robot's copies of its peers' maps are updated too, so coverage travels along
a chain of robots in range, as in the code, where each robot's DSP held every robot's map.

The state is the map and the previous footprint; given the same inputs a step is deterministic.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .grid import THESIS_GRID, Grid
from .maps import CoverageMap, SensingTrace
from .objectives import avoidance_proximity
from .params import ControllerParams, MapSharing
from .unicycle import UnicycleCommand, unicycle_command

__all__ = ["ControllerDiagnostics", "CoverageController"]


class ControllerDiagnostics(NamedTuple):
    """What the last step computed.

    Attributes:
        objective: ``v_i``, the combined avoidance/proximity objective.
        b_ap: ``(2,)`` ``∇v_i``, 1/m.
        b_c: ``(2,)`` ``a_i``, the coverage gradient.
        merged: ids of the peers whose maps were merged this step.
        command: the command returned.
    """

    objective: float
    b_ap: NDArray[np.float64]
    b_c: NDArray[np.float64]
    merged: tuple[Hashable, ...]
    command: UnicycleCommand


class CoverageController:
    """The safe coverage controller of robot ``robot_id``.

    Args:
        robot_id: this robot's id (must not appear among the peers given to :meth:`step`).
        params: its parameters (thesis defaults).
        grid: the coverage grid (thesis 160 × 160, 0.03125 m).
        preference: optional ``(n_rows, n_cols)`` preference map ``φ >= 0`` for ``a_i``.

    Attributes:
        map: the robot's own :class:`CoverageMap`.
        last: :class:`ControllerDiagnostics` of the last step (``None`` before the first).
    """

    def __init__(
        self,
        robot_id: Hashable,
        params: ControllerParams = ControllerParams(),
        grid: Grid = THESIS_GRID,
        preference: ArrayLike | None = None,
        escape=None,
    ):
        if not isinstance(params, ControllerParams):
            raise ValueError(f"CoverageController: params must be ControllerParams, got {type(params).__name__}")
        self.robot_id = robot_id
        self.params = params
        self.grid = grid
        self.map = CoverageMap(grid, params.c_star)
        self.trace = SensingTrace(grid, params.sensing)
        if preference is not None:
            phi = np.array(preference, dtype=float)
            if phi.shape != grid.shape or not np.all(phi >= 0):
                raise ValueError(
                    f"CoverageController: preference must be a {grid.shape} array >= 0, got shape {phi.shape}")
            preference = phi
        self.preference = preference
        self.escape = escape  # a testbed.coverage.escape.EscapeLaw, or None (the thesis's law)
        self.last: ControllerDiagnostics | None = None

    def step(
        self,
        pose: ArrayLike,
        dt_s: float,
        robots_m: Mapping[Hashable, ArrayLike] | None = None,
        obstacles_m: Mapping[Hashable, ArrayLike] | None = None,
        peer_maps: Mapping[Hashable, CoverageMap] | None = None,
    ) -> UnicycleCommand:
        """One control step.

        Args:
            pose: ``(x, y, θ)`` of this robot, metres and radians.
            dt_s: seconds since the previous step (>= 0).
            robots_m: other robot id → ``(2,)`` position, metres.
            obstacles_m: obstacle id → ``(2,)`` position, metres.
            peer_maps: peer id → its :class:`CoverageMap`; merged when the peer (whose position
                must be in ``robots_m``) is within proximity. Read only, except with the DSP's chain
                sharing, which merges into them too.

        Returns:
            The :class:`UnicycleCommand` ``(speed_mps, yaw_rate_radps)``.
        """
        robots_m = {} if robots_m is None else robots_m
        obstacles_m = {} if obstacles_m is None else obstacles_m
        peer_maps = {} if peer_maps is None else peer_maps
        arr = np.asarray(pose, dtype=float)
        if arr.shape != (3,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"CoverageController.step: pose must be a finite (x, y, theta), got {pose!r}")
        if self.robot_id in robots_m:
            raise ValueError(
                f"CoverageController.step: robots_m must hold the other robots, not this one ({self.robot_id!r})")
        position = arr[:2]
        increment = self.trace.advance(position, dt_s)
        self.map.add(increment)
        for peer_id in peer_maps:
            if peer_id not in robots_m:
                raise ValueError(
                    f"CoverageController.step: peer_maps[{peer_id!r}] given without its position in robots_m")
        chain = self.params.map_sharing is MapSharing.DSP_CHAIN
        merged = [] if chain else self._merge_own(position, robots_m, peer_maps)
        objective, b_ap = avoidance_proximity(position, robots_m, obstacles_m, self.params)
        b_c = self.map.gradient(increment.current, self.preference)
        if chain:
            merged = self._merge_chain(position, robots_m, peer_maps)
        if self.escape is not None:
            b_c = self.escape.step(dt_s, position, b_c, self.map, self.params.gains.k_c, robots_m)
        command = unicycle_command(float(arr[2]), b_ap, b_c, self.params.gains)
        self.last = ControllerDiagnostics(objective, b_ap, b_c, tuple(merged), command)
        return command

    def _merge_own(self, position, robots_m, peer_maps) -> list:
        merged = []
        for peer_id, peer_map in peer_maps.items():
            offset = position - np.asarray(robots_m[peer_id], dtype=float)
            if math.hypot(offset[0], offset[1]) <= self.params.pair(peer_id).proximity.radius_m:
                self.map.merge_max(peer_map)
                merged.append(peer_id)
        return merged

    def _merge_chain(self, position, robots_m, peer_maps) -> list:
        """The DSP's pairwise merge (``for i < j: if D <= D_PROX: both = max``), in place."""
        maps = {self.robot_id: self.map, **peer_maps}
        where = {self.robot_id: position, **{j: np.asarray(robots_m[j], dtype=float) for j in peer_maps}}
        try:
            order = sorted(maps)
        except TypeError:
            order = sorted(maps, key=str)
        merged = []
        for a, i in enumerate(order):
            for j in order[a + 1:]:
                if i == self.robot_id or j == self.robot_id:
                    other = j if i == self.robot_id else i
                    radius = self.params.pair(other).proximity.radius_m
                else:
                    radius = self.params.robot_pair.proximity.radius_m
                offset = where[i] - where[j]
                if math.hypot(offset[0], offset[1]) <= radius:
                    maps[i].merge_max(maps[j])
                    maps[j].values[...] = maps[i].values
                    if self.robot_id in (i, j):
                        merged.append(j if i == self.robot_id else i)
        return merged
