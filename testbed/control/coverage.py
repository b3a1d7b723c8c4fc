"""The thesis's safe coverage controller as an agent plug-in (`controller: coverage`).

The maths is `testbed.coverage`; this adapter keeps, besides the robot's own map, a map for every
peer built from the peer's sensing at the positions this robot knows (its mocap frames and the
peers' shared estimates), because the thesis robots could not send 160 x 160 maps over the radio
and simulated the sharing the same way (thesis section 5.2). A peer's map is merged into the
robot's own when the peer is within the proximity distance.

Parameters (scenario `agent.params`, thesis values by default):
  k_c [-] coverage gain (1.5e-4), k_hat [-] avoidance/proximity gain (1.25), k_omega [1/s] (1),
  R_m [m] avoidance detection radius (1.0), r_m [m] safety radius (0.5), inner_factor [-] (0.2),
  gamma_a [-] (0.025), R_hat_m [m] proximity radius (3.0; the thesis text says 1.5),
  gamma_p [-] (0.075), delta [-] (2), avoid_robots, avoid_obstacles, proximity [bool] (true),
  heading: "resultant" (default) or "thesis_angle_sum" (thesis-faithful option, see
  testbed.coverage.unicycle), inner_value: "thesis" (default: the avoidance value is 0 inside r,
  as the thesis; a pair already inside r then pushes nothing) or "modified" (k r in the value
  too, so it keeps pushing; see testbed.coverage.objectives).
The agent adds `context`: obstacles, every robot's sensing, the grid and C* (from the scenario).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..coverage.controller import CoverageController
from ..coverage.grid import Grid
from ..coverage.maps import CoverageMap, SensingTrace
from ..coverage.params import (AvoidanceParams, ControllerParams, HeadingMode, PairParams, ProximityParams,
                               SensingParams, UnicycleGains)
from .base import Command, Controller, Pose

DEFAULTS = {"k_c": 1.5e-4, "k_hat": 1.25, "k_omega": 1.0, "R_m": 1.0, "r_m": 0.5, "inner_factor": 0.2,
            "gamma_a": 0.025, "R_hat_m": 3.0, "gamma_p": 0.075, "delta": 2.0, "avoid_robots": True,
            "avoid_obstacles": True, "proximity": True, "heading": "resultant",
            "inner_value": "thesis"}


class CoverageAgentController(Controller):
    name = "coverage"

    def __init__(self, params: Mapping, context: Mapping | None = None):
        unknown = set(params) - set(DEFAULTS)
        if unknown:
            raise ValueError(f"coverage controller: unknown parameter(s) {sorted(unknown)}; allowed: {sorted(DEFAULTS)}")
        p = {**DEFAULTS, **params}
        ctx = dict(context or {})
        self.index = int(ctx.get("self_index", 0))
        sensing = {int(k): SensingParams(float(v[0]), float(v[1])) for k, v in ctx.get("sensing", {self.index: (12.0, 0.25)}).items()}
        self.obstacles = {str(k): np.asarray(v, dtype=float) for k, v in ctx.get("obstacles", {}).items()}
        grid = ctx.get("grid") or Grid()
        c_star = float(ctx.get("c_star", 40.0))
        pair = PairParams(
            avoidance=AvoidanceParams(float(p["R_m"]), float(p["r_m"]), float(p["inner_factor"]), float(p["gamma_a"]),
                                      enabled=bool(p["avoid_robots"]), inner_value=str(p["inner_value"])),
            proximity=ProximityParams(float(p["R_hat_m"]), float(p["gamma_p"]), enabled=bool(p["proximity"])),
        )
        obstacle = AvoidanceParams(float(p["R_m"]), float(p["r_m"]), float(p["inner_factor"]), float(p["gamma_a"]),
                                   enabled=bool(p["avoid_obstacles"]), inner_value=str(p["inner_value"]))
        try:
            heading = HeadingMode(p["heading"])
        except ValueError:
            raise ValueError(f"coverage controller: heading must be 'resultant' or 'thesis_angle_sum', got {p['heading']!r}") from None
        params = ControllerParams(
            sensing=sensing.get(self.index, SensingParams()), c_star=c_star,
            gains=UnicycleGains(float(p["k_hat"]), float(p["k_c"]), float(p["k_omega"]), heading),
            delta=float(p["delta"]), robot_pair=pair, obstacle=obstacle,
        )
        self.core = CoverageController(self.index, params, grid)
        self.peer_maps = {j: CoverageMap(grid, c_star) for j in sensing if j != self.index}
        self.peer_traces = {j: SensingTrace(grid, sensing[j]) for j in self.peer_maps}
        self.t_prev: float | None = None

    def compute(self, t_s: float, own: Pose, peers: Mapping[int, Pose]) -> Command:
        dt = 0.0 if self.t_prev is None else max(0.0, t_s - self.t_prev)
        self.t_prev = t_s
        known = {j: np.array([pp.x_m, pp.y_m]) for j, pp in peers.items() if j != self.index}
        for j, pos in known.items():
            if j in self.peer_maps:
                self.peer_maps[j].add(self.peer_traces[j].advance(pos, dt))
        maps = {j: m for j, m in self.peer_maps.items() if j in known}
        cmd = self.core.step(np.array([own.x_m, own.y_m, own.yaw_rad]), dt, known, self.obstacles, maps)
        return Command(float(cmd.speed_mps), float(cmd.yaw_rate_radps))

    def reset(self) -> None:
        self.t_prev = None

    @property
    def own_map(self) -> CoverageMap:
        return self.core.map

    def coverage_map(self) -> CoverageMap:
        return self.core.map


def coverage_from_params(params: Mapping[str, object], rng: np.random.Generator | None) -> CoverageAgentController:
    params = dict(params)
    context = params.pop("context", None)
    return CoverageAgentController(params, context)
