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
  heading: "resultant" (default), "thesis_angle_sum" or "thesis_dsp" (thesis-faithful options, see
  testbed.coverage.unicycle), map_sharing: "before_gradient" (default) or "dsp_chain" (see
  testbed.coverage.controller), inner_value: "thesis" (default: the avoidance value is 0 inside r,
  as the thesis; a pair already inside r then pushes nothing) or "modified" (k r in the value
  too, so it keeps pushing; see testbed.coverage.objectives).
Per pair (the thesis sets every parameter per pair): `pairs: {peer_id: {...}}` overrides any of
  R_m, r_m, inner_factor, gamma_a, R_hat_m, gamma_p, avoid, proximity, inner_value towards that
  robot; `obstacle_pairs: {obstacle_id: {...}}` any of R_m, r_m, inner_factor, gamma_a, avoid,
  inner_value towards that obstacle.
Preference map phi (T 13): `preference: {default: 1.0, regions: [{rect: [x_min, x_max, y_min,
  y_max], weight: w}, ...]}` (m; later regions win), weighting where coverage is wanted.
Boundary (opt-in): `boundary: true` avoids the arena's edges like obstacles (`boundary_r_m`,
  `boundary_R_m`), each edge's nearest point an obstacle of the avoidance objective.
Escape (past the thesis, opt-in): `escape: {stall_s, stall_gain, covered_level, speed_mps,
  arrive_m, give_up_s, clearance_m}` (any subset; see testbed.coverage.escape).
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
from ..plugin import Controller, Observation, Outputs, Setup
from ..scenario.controller_params import COVERAGE_DEFAULTS, CoverageParams
from .base import Command, ControlLaw, Pose

DEFAULTS = COVERAGE_DEFAULTS  # the scenario schema is the one source of the defaults
_PAIR_KEYS = {"R_m", "r_m", "inner_factor", "gamma_a", "R_hat_m", "gamma_p", "avoid", "proximity", "inner_value"}
_OBSTACLE_KEYS = {"R_m", "r_m", "inner_factor", "gamma_a", "avoid", "inner_value"}


EDGES = ("edge_x0", "edge_x1", "edge_y0", "edge_y1")


def edge_points(x_m: float, y_m: float, arena_m: tuple[float, float]) -> dict[str, np.ndarray]:
    """The nearest point of each arena edge to (x, y): as an obstacle there, the avoidance
    gradient is the edge's normal and its distance the robot's distance to the edge."""
    w, h = arena_m
    return {"edge_x0": np.array([0.0, y_m]), "edge_x1": np.array([w, y_m]),
            "edge_y0": np.array([x_m, 0.0]), "edge_y1": np.array([x_m, h])}


def _avoidance(p: Mapping, enabled: bool) -> AvoidanceParams:
    return AvoidanceParams(float(p["R_m"]), float(p["r_m"]), float(p["inner_factor"]), float(p["gamma_a"]),
                           enabled=enabled, inner_value=str(p["inner_value"]))


def _overrides(name: str, table, allowed: set) -> dict:
    if not isinstance(table, Mapping):
        raise ValueError(f"coverage controller: {name} must be a mapping id -> parameters, got {type(table).__name__}")
    for key, over in table.items():
        if not isinstance(over, Mapping) or set(over) - allowed:
            bad = sorted(set(over) - allowed) if isinstance(over, Mapping) else over
            raise ValueError(f"coverage controller: {name}[{key!r}]: unknown parameter(s) {bad}; allowed: {sorted(allowed)}")
    return dict(table)


def preference_map(spec, grid: Grid) -> np.ndarray | None:
    """phi on the grid's nodes from {default, regions: [{rect: [x0, x1, y0, y1], weight}]}."""
    if spec is None:
        return None
    if not isinstance(spec, Mapping) or set(spec) - {"default", "regions"}:
        raise ValueError(f"coverage controller: preference must be {{default, regions}}, got {spec!r}")
    phi = np.full(grid.shape, float(spec.get("default", 1.0)))
    X, Y = np.meshgrid(grid.x_m, grid.y_m)
    for k, reg in enumerate(spec.get("regions", [])):
        try:
            x0, x1, y0, y1 = (float(v) for v in reg["rect"])
            w = float(reg["weight"])
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"coverage controller: preference.regions[{k}] must be {{rect: [x_min, x_max, y_min, y_max], weight}}, got {reg!r}") from None
        phi[(X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1)] = w
    if not np.all(np.isfinite(phi)) or np.any(phi < 0) or not np.any(phi > 0):
        raise ValueError("coverage controller: preference weights must be finite, >= 0 and not all 0")
    return phi


class CoverageAgentController(ControlLaw):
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
        pair = PairParams(avoidance=_avoidance(p, bool(p["avoid_robots"])),
                          proximity=ProximityParams(float(p["R_hat_m"]), float(p["gamma_p"]), enabled=bool(p["proximity"])))
        obstacle = _avoidance(p, bool(p["avoid_obstacles"]))
        # Overrides name robots and obstacles by their scenario ids; peers are known by index.
        index_of = {rid: k for k, rid in enumerate(ctx.get("robot_ids", []))}
        robot_pairs = {}
        for rid, over in _overrides("pairs", p["pairs"], _PAIR_KEYS).items():
            q = {**p, **over}
            j = index_of.get(rid)
            if context is not None and j is None:
                raise ValueError(f"coverage controller: pairs[{rid!r}]: no robot {rid!r}")
            robot_pairs[j] = PairParams(
                avoidance=_avoidance(q, bool(over.get("avoid", p["avoid_robots"]))),
                proximity=ProximityParams(float(q["R_hat_m"]), float(q["gamma_p"]), enabled=bool(q["proximity"])))
        obstacle_pairs = {}
        for oid, over in _overrides("obstacle_pairs", p["obstacle_pairs"], _OBSTACLE_KEYS).items():
            if context is not None and str(oid) not in self.obstacles:
                raise ValueError(f"coverage controller: obstacle_pairs[{oid!r}]: no obstacle {oid!r}")
            obstacle_pairs[str(oid)] = _avoidance({**p, **over}, bool(over.get("avoid", p["avoid_obstacles"])))
        # The arena's edges as obstacles: each edge's nearest point, with the boundary's radii.
        self.arena = tuple(float(v) for v in ctx.get("arena_m", (5.0, 5.0))) if p["boundary"] else None
        if self.arena is not None:
            edge = _avoidance({**p, "r_m": p["boundary_r_m"], "R_m": p["boundary_R_m"]}, True)
            obstacle_pairs.update({e: edge for e in EDGES})
        try:
            heading = HeadingMode(p["heading"])
        except ValueError:
            raise ValueError(f"coverage controller: heading must be one of {[m.value for m in HeadingMode]}, got {p['heading']!r}") from None
        params = ControllerParams(
            sensing=sensing.get(self.index, SensingParams()), c_star=c_star,
            gains=UnicycleGains(float(p["k_hat"]), float(p["k_c"]), float(p["k_omega"]), heading),
            delta=float(p["delta"]), robot_pair=pair, obstacle=obstacle,
            robot_pairs={j: v for j, v in robot_pairs.items() if j is not None}, obstacles=obstacle_pairs,
            map_sharing=p["map_sharing"],
        )
        escape = None
        if p["escape"] is not None:
            from ..coverage.escape import EscapeLaw, EscapeParams
            from ..scenario.controller_params import Escape
            escape = EscapeLaw(EscapeParams(**Escape.model_validate(dict(p["escape"])).model_dump()), self.obstacles,
                               sensing[self.index].radius_m)
        self.core = CoverageController(self.index, params, grid, preference=preference_map(p["preference"], grid),
                                       escape=escape)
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
        obstacles = self.obstacles if self.arena is None else {**self.obstacles, **edge_points(own.x_m, own.y_m, self.arena)}
        cmd = self.core.step(np.array([own.x_m, own.y_m, own.yaw_rad]), dt, known, obstacles, maps)
        return Command(float(cmd.speed_mps), float(cmd.yaw_rate_radps))

    def reset(self) -> None:
        self.t_prev = None

    def coverage_map(self) -> CoverageMap:
        """The robot's own map (its sensing, merged with peers met within R-hat)."""
        return self.core.map


def coverage_from_params(params: Mapping[str, object], rng: np.random.Generator | None) -> CoverageAgentController:
    params = dict(params)
    context = params.pop("context", None)
    return CoverageAgentController(params, context)


class Coverage(Controller):
    """The ``coverage`` plug-in: the thesis's safe coverage law (parameters: ``CoverageParams``).

    Its context comes from the run: the robot's index, every robot's id and sensing, the
    obstacles and the arena from ``Setup.world``; the grid and C* from the scenario's coverage
    block. Not built at validation: a robot keeps a map per peer (about 0.2 MB each at the
    thesis grid), and its parameters are checked in full by ``CoverageParams``.
    """

    Params = CoverageParams
    uses_peers = True
    construct_on_validate = False

    def __init__(self, params: CoverageParams, setup: Setup) -> None:
        w = setup.world
        context = {
            "self_index": setup.robot.index, "robot_ids": [r.id for r in w.robots],
            "sensing": {r.index: (r.sensing_peak, r.sensing_radius_m) for r in w.robots},
            "obstacles": {o.id: (o.x_m, o.y_m) for o in w.obstacles}, "arena_m": tuple(w.arena_m),
        }
        if setup.scenario is not None:
            from ..runtime.config import coverage_grid
            context.update(grid=coverage_grid(setup.scenario), c_star=setup.scenario.coverage.c_star)
        self.law = CoverageAgentController(params.model_dump(exclude_unset=True), context)

    def step(self, obs: Observation, out: Outputs) -> Command:
        return self.law.compute(obs.t_s, obs.estimate.pose, obs.peers)

    def coverage_map(self) -> CoverageMap:
        return self.law.coverage_map()
