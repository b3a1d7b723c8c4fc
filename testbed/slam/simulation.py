"""The paper's simulation study (§VI, Table I) as a pure, seeded loop (no physics, no processes).

One episode: the robot starts at a known pose (small prior), sees every beacon at step 0 and maps
it from that first observation; then, every step, the planner picks ``γ`` from the estimate, the
true robot moves with actuator noise (S 18), the EKF predicts with the commanded ``[v, γ]``,
the sensor measures the true beacons with noise (S 20) and the EKF updates. Recorded per step:
``tr(P)/M``, the NEES of the whole state and the planning time.

Choices where the paper is silent (the tool prints them and writes them into its JSON):
- step ``T = 1 s``, speed ``v = 0.5 m/s``; the circle's turn rate ``v/4.5 m`` gives a circle
  of radius 4.5 m about the origin (the robot starts at ``(0, −4.5)`` heading east), about one
  lap in 50 steps like Fig. 1;
- actuator noise ``σ_v = 0.05 m/s``, ``σ_γ = 0.02 rad/s``; range noise ``σ_r = 0.5 m``, bearing
  noise ``σ_θ = 1°`` ("near bearing-only": at 4 m a bearing is worth 7 cm sideways);
- prior pose covariance ``diag(1e-4 m², 1e-4 m², 1e-5 rad²)``;
- the sensor does not measure beacons closer than 1 m. The paper observes every beacon at every
  step; but its planners, chasing bearing information (which grows as 1/r²), then drive right
  past beacons, where the EKF's linearisation fails (NEES in the thousands at 0.2 m). Under
  Assumption II the planners know the limit, so they keep clear of it;
- control set ``Γ``: ``|Γ|`` turn rates evenly in ``[−0.3, 0.3] rad/s`` (Table I's Ctr: 3 with 3
  beacons, 7 with 7);
- beacons drawn afresh for every run, uniformly in ``[−5, 5]²``, at least 2.5 m from the start
  and 1 m from each other (so no layout is picked to suit one planner); a fixed layout can be
  given instead (:data:`BEACONS_3`, :data:`BEACONS_7` are examples).
Random streams per run are seeded from ``(seed, run)`` and drawn in the same amounts whatever the
planner does (common random numbers: same layout, same noise), so planners differ only by their
decisions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ._checks import count
from .ekf import SlamEstimate, observations_from_array, predict, update
from .errors import SlamArgumentError
from .models import MotionModel, RangeBearingSensor, wrap_angle
from .planner import CirclePlanner, GreedyPlanner, MultiStepPlanner, Planner, PlanningModel

__all__ = [
    "BEACONS_3",
    "BEACONS_7",
    "ARENA_HALF_WIDTH_M",
    "SlamSetup",
    "EpisodeResult",
    "make_planner",
    "paper_setup",
    "run_episode",
    "nees",
]

#: Random layouts are drawn in ``[−ARENA_HALF_WIDTH_M, ARENA_HALF_WIDTH_M]²``.
ARENA_HALF_WIDTH_M = 5.0
#: An example layout of three beacons (m).
BEACONS_3 = ((-3.0, 1.5), (2.5, 2.5), (1.0, -2.0))
#: An example layout of seven beacons (m): the three above and four more.
BEACONS_7 = BEACONS_3 + ((-4.0, -3.0), (4.0, -1.0), (-1.0, 4.0), (5.0, 4.5))


@dataclass(frozen=True)
class SlamSetup:
    """One simulation set-up; see the module doc for where the defaults come from.

    Attributes:
        n_beacons: number of beacons (the paper's "Mrk").
        beacons_xy: a fixed true layout, m; ``None`` (default) draws one per run.
        steps: number of steps (the paper's "Loop").
        n_controls: ``|Γ|`` (the paper's "Ctr").
        dt_s: step ``T``, s.
        speed_mps: ``v``, m/s.
        max_turn_rate_radps: ``Γ`` spans ``[−γ_max, γ_max]``.
        circle_radius_m: the circle planner's radius; ``γ = v / radius``.
        sigma_speed_mps, sigma_turn_rate_radps: actuator noise.
        sigma_range_m, sigma_bearing_rad: sensor noise.
        min_range_m: beacons closer than this are not measured (see the module doc).
        pose0: true and estimated start pose ``[x_m, y_m, φ_rad]``.
        pose_var0: diagonal of the prior pose covariance (m², m², rad²).
    """

    n_beacons: int
    beacons_xy: tuple[tuple[float, float], ...] | None = None
    steps: int = 50
    n_controls: int = 3
    dt_s: float = 1.0
    speed_mps: float = 0.5
    max_turn_rate_radps: float = 0.3
    circle_radius_m: float = 4.5
    sigma_speed_mps: float = 0.05
    sigma_turn_rate_radps: float = 0.02
    sigma_range_m: float = 0.5
    sigma_bearing_rad: float = float(np.deg2rad(1.0))
    min_range_m: float = 1.0
    pose0: tuple[float, float, float] = (0.0, -4.5, 0.0)
    pose_var0: tuple[float, float, float] = (1e-4, 1e-4, 1e-5)

    def __post_init__(self) -> None:
        count("SlamSetup", "n_beacons", self.n_beacons)
        count("SlamSetup", "steps", self.steps)
        count("SlamSetup", "n_controls", self.n_controls)
        if self.beacons_xy is not None:
            b = np.asarray(self.beacons_xy, dtype=float)
            if b.shape != (self.n_beacons, 2) or not np.all(np.isfinite(b)):
                raise SlamArgumentError(
                    f"SlamSetup: beacons_xy must be finite with shape ({self.n_beacons}, 2), got shape {b.shape}"
                )

    def layout(self, rng: np.random.Generator) -> np.ndarray:
        """(m, 2) true beacon positions: the fixed layout, or a fresh one drawn from ``rng``."""
        if self.beacons_xy is not None:
            return np.asarray(self.beacons_xy, dtype=float)
        start = np.asarray(self.pose0[:2], dtype=float)
        out: list[np.ndarray] = []
        while len(out) < self.n_beacons:
            b = rng.uniform(-ARENA_HALF_WIDTH_M, ARENA_HALF_WIDTH_M, size=2)
            if np.hypot(*(b - start)) >= 2.5 and all(np.hypot(*(b - o)) >= 1.0 for o in out):
                out.append(b)
        return np.array(out)

    @property
    def motion(self) -> MotionModel:
        return MotionModel(self.dt_s, self.sigma_speed_mps, self.sigma_turn_rate_radps)

    @property
    def sensor(self) -> RangeBearingSensor:
        return RangeBearingSensor(self.sigma_range_m, self.sigma_bearing_rad, min_range_m=self.min_range_m)

    @property
    def planning_model(self) -> PlanningModel:
        return PlanningModel.evenly_spaced(
            self.motion, self.sensor, self.speed_mps, self.max_turn_rate_radps, self.n_controls
        )

    @property
    def circle_turn_rate_radps(self) -> float:
        return self.speed_mps / self.circle_radius_m

    def describe(self) -> dict:
        """The set-up as plain data (units in the names), for reports."""
        return {
            "n_beacons": self.n_beacons,
            "beacons_xy_m": (
                "drawn per run, uniform in [-5, 5]² m, >= 2.5 m from the start and >= 1 m apart"
                if self.beacons_xy is None
                else [list(map(float, p)) for p in self.beacons_xy]
            ),
            "steps": self.steps,
            "turn_rates_radps": list(self.planning_model.turn_rates_radps),
            "circle_turn_rate_radps": self.circle_turn_rate_radps,
            "circle_radius_m": self.circle_radius_m,
            "dt_s": self.dt_s,
            "speed_mps": self.speed_mps,
            "sigma_speed_mps": self.sigma_speed_mps,
            "sigma_turn_rate_radps": self.sigma_turn_rate_radps,
            "sigma_range_m": self.sigma_range_m,
            "sigma_bearing_rad": self.sigma_bearing_rad,
            "sigma_bearing_deg": float(np.rad2deg(self.sigma_bearing_rad)),
            "min_range_m": self.min_range_m,
            "pose0": list(self.pose0),
            "pose_var0": list(self.pose_var0),
        }


def paper_setup(n_beacons: int, steps: int) -> SlamSetup:
    """Table I's cells: 3 or 7 beacons (with 3 or 7 controls), any number of steps; layouts per run."""
    if n_beacons not in (3, 7):
        raise SlamArgumentError(f"paper_setup: n_beacons must be 3 or 7 (Table I), got {n_beacons!r}")
    return SlamSetup(n_beacons, steps=steps, n_controls=n_beacons)


def make_planner(setup: SlamSetup, name: str, horizon_steps: int | None = None) -> Planner:
    """``"circle"``, ``"greedy"`` or ``"multistep"`` (horizon ``N₀``; None = to the mission's end)."""
    if name == "circle":
        return CirclePlanner(setup.circle_turn_rate_radps)
    if name == "greedy":
        return GreedyPlanner(setup.planning_model)
    if name == "multistep":
        return MultiStepPlanner(setup.planning_model, horizon_steps=horizon_steps)
    raise SlamArgumentError(f"make_planner: name must be 'circle', 'greedy' or 'multistep', got {name!r}")


@dataclass(frozen=True)
class EpisodeResult:
    """One episode's record; index 0 is step 0 (after mapping the beacons, before moving).

    Attributes:
        trace_per_state: (steps+1,) ``tr(P)/M``.
        nees: (steps+1,) normalised estimation error squared of the whole state (dimension M).
        plan_time_s: (steps,) wall time of each planning call, s.
        nodes_evaluated: (steps,) covariance propagations of each planning call.
        subtrees_pruned: (steps,) subtrees the bound skipped in each planning call.
        controls_radps: (steps,) applied turn rates.
        true_poses: (steps+1, 3); est_poses: (steps+1, 3).
        beacons_xy: (m, 2) the run's true beacon layout.
        final: the final estimate (for the beacons' ellipses).
    """

    trace_per_state: np.ndarray
    nees: np.ndarray
    plan_time_s: np.ndarray
    nodes_evaluated: np.ndarray
    subtrees_pruned: np.ndarray
    controls_radps: np.ndarray
    true_poses: np.ndarray
    est_poses: np.ndarray
    beacons_xy: np.ndarray
    final: SlamEstimate = field(repr=False)


def nees(estimate: SlamEstimate, true_pose, true_beacons_xy) -> float:
    """``eᵀ P⁻¹ e`` with ``e`` the error of pose and beacons (heading error wrapped)."""
    truth = np.concatenate([np.asarray(true_pose, float), np.asarray(true_beacons_xy, float)[list(estimate.beacon_ids)].reshape(-1)])
    e = truth - estimate.mean
    e[2] = wrap_angle(e[2])
    return float(e @ np.linalg.solve(estimate.cov, e))


def _streams(seed: int, run: int) -> dict[str, np.random.Generator]:
    names = ("prior", "actuator", "sensor", "layout")
    return {n: np.random.default_rng([int(seed), int(run), k]) for k, n in enumerate(names)}


def run_episode(setup: SlamSetup, planner: Planner, seed: int = 0, run: int = 0) -> EpisodeResult:
    """Simulate one episode of ``setup`` driven by ``planner``."""
    if not isinstance(planner, Planner):
        raise SlamArgumentError(f"run_episode: planner must implement Planner, got {type(planner).__name__}")
    rngs = _streams(seed, run)
    motion, sensor = setup.motion, setup.sensor
    beacons = setup.layout(rngs["layout"])
    ids = list(range(beacons.shape[0]))
    P0 = np.diag(setup.pose_var0)
    est = SlamEstimate.initial(setup.pose0, P0)
    truth = np.asarray(setup.pose0, float) + np.linalg.cholesky(P0) @ rngs["prior"].standard_normal(3)
    steps = int(setup.steps)
    trace = np.empty(steps + 1)
    nees_ = np.empty(steps + 1)
    plan_t = np.empty(steps)
    nodes = np.zeros(steps, dtype=np.int64)
    pruned = np.zeros(steps, dtype=np.int64)
    ctrl = np.empty(steps)
    tposes = np.empty((steps + 1, 3))
    eposes = np.empty((steps + 1, 3))
    z, seen = sensor.simulate(truth, beacons, rngs["sensor"])
    est = update(est, sensor, observations_from_array(z, seen, ids))
    trace[0], nees_[0], tposes[0], eposes[0] = est.trace_per_state, nees(est, truth, beacons), truth, est.pose
    for k in range(steps):
        t0 = time.perf_counter()
        decision = planner.plan(est, steps - k)
        plan_t[k] = time.perf_counter() - t0
        gamma = float(decision.turn_rate_radps)
        ctrl[k], nodes[k], pruned[k] = gamma, decision.nodes_evaluated, decision.subtrees_pruned
        noise = np.array([setup.sigma_speed_mps, setup.sigma_turn_rate_radps]) * rngs["actuator"].standard_normal(2)
        truth = motion.step(truth, setup.speed_mps, gamma, noise)
        est = predict(est, motion, setup.speed_mps, gamma)
        z, seen = sensor.simulate(truth, beacons, rngs["sensor"])
        est = update(est, sensor, observations_from_array(z, seen, ids))
        trace[k + 1] = est.trace_per_state
        nees_[k + 1] = nees(est, truth, beacons)
        tposes[k + 1], eposes[k + 1] = truth, est.pose
    return EpisodeResult(trace, nees_, plan_t, nodes, pruned, ctrl, tposes, eposes, beacons, est)
