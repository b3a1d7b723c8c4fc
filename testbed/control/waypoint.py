"""The ``waypoint`` controller: a PI go-to-point law like the thesis's ``xy_control``.

The thesis's Experiment 5 robot drove to random target positions with this kind of controller,
and its code calls ``xy_control`` (a lab library: distance and heading error in, speed and turn
out). The structure kept from it:

- heading error e = wrap(α − θ), α the bearing of the waypoint; turn rate from e (thesis gain 2);
- spin in place when the commanded turn rate exceeds a threshold (thesis ``turn_thres`` 1.0:
  "helps with unbalanced wheel slipping");
- an arrival radius (thesis 0.0762 m = 0.25 ft) and a "near" radius (0.1524 m = 0.5 ft) inside
  which the robot drives backwards if it has overshot instead of turning round.

Changes, each for a reason:
- speed falls with distance, v = min(v_max, k_v·d)·max(0, cos e), so the robot slows into the
  waypoint and does not drive off sideways while turning (the thesis drove at a constant speed);
- an integral term on e (the "PI"), clamped and reset at each new waypoint, removes a steady
  heading bias such as an uneven skid-steer drive;
- inside the near radius the thesis stops turning altogether, which its own comment admits can
  make the robot bounce back and forth on a line that misses the arrival circle; here the robot
  keeps a proportional heading correction on the folded error (towards the waypoint when it is
  ahead, away from it when reversing), which converges.

Waypoints come from a ``WaypointList`` (cycled or not) or ``RandomWaypoints`` drawn uniformly in
a rectangle from a numpy Generator. Units: m, s, rad; poses in the arena frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator
from typing import Literal

from testbed.control.base import STOP, Command, ControlLaw, Pose
from testbed.plugin import Controller, Observation, Outputs, Setup


def _wrap(a: float) -> float:
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@dataclass(frozen=True)
class WaypointGains:
    """Gains and limits of the go-to-point law.

    v_max_mps: speed limit (m/s).
    k_v_per_s: speed per metre of distance (1/s); the robot slows inside v_max / k_v.
    k_p_per_s: turn rate per radian of heading error (1/s); thesis 2.
    k_i_per_s2: integral gain on heading error (1/s²).
    integral_limit_radps: cap on the integral term's contribution (rad/s), anti-windup.
    omega_max_radps: turn-rate limit (rad/s).
    spin_threshold_radps: above this commanded turn rate the robot turns on the spot; thesis 1.0.
    arrive_radius_m: a waypoint closer than this is reached (m); thesis 0.0762.
    near_radius_m: inside this the robot reverses rather than turning round (m); thesis 0.1524.
    """

    v_max_mps: float = 0.3
    k_v_per_s: float = 1.0
    k_p_per_s: float = 2.0
    k_i_per_s2: float = 0.1
    integral_limit_radps: float = 0.3
    omega_max_radps: float = 2.0
    spin_threshold_radps: float = 1.0
    arrive_radius_m: float = 0.0762
    near_radius_m: float = 0.1524

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"WaypointGains: {f.name} must be finite and >= 0, got {value!r}")
        if not self.arrive_radius_m > 0.0:
            raise ValueError(f"WaypointGains: arrive_radius_m must be positive, got {self.arrive_radius_m!r}")
        if self.near_radius_m < self.arrive_radius_m:
            raise ValueError(
                f"WaypointGains: near_radius_m ({self.near_radius_m}) must be >= arrive_radius_m "
                f"({self.arrive_radius_m})"
            )


@dataclass
class WaypointList:
    """Fixed waypoints (K, 2) in metres, visited in order; ``cycle`` restarts after the last."""

    points: np.ndarray
    cycle: bool = False
    index: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        p = np.array(self.points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 1 or not np.all(np.isfinite(p)):
            raise ValueError(f"WaypointList: points must be a finite (K, 2) array with K >= 1, got shape {p.shape}")
        self.points = p

    def next(self) -> tuple[float, float] | None:
        """The next waypoint, or None when the list is done (and not cycling)."""
        if self.index >= len(self.points):
            if not self.cycle:
                return None
            self.index = 0
        x, y = self.points[self.index]
        self.index += 1
        return float(x), float(y)

    def reset(self) -> None:
        self.index = 0


@dataclass
class RandomWaypoints:
    """Endless waypoints uniform in a rectangle ``region`` = (x_min, x_max, y_min, y_max) (m).

    min_step_m: redraw until a waypoint is at least this far from the previous one (m), so the
    robot is not handed a point it is already at.
    """

    region: tuple[float, float, float, float]
    rng: np.random.Generator
    min_step_m: float = 0.0
    _last: tuple[float, float] | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        x0, x1, y0, y1 = self.region
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"RandomWaypoints: region must be (x_min, x_max, y_min, y_max) with max > min, got {self.region!r}")
        diag = math.hypot(x1 - x0, y1 - y0)
        if not 0.0 <= self.min_step_m < 0.5 * diag:
            raise ValueError(f"RandomWaypoints: min_step_m must be in [0, {0.5 * diag:.3f}) for this region, got {self.min_step_m!r}")

    def next(self) -> tuple[float, float]:
        x0, x1, y0, y1 = self.region
        while True:
            p = (float(self.rng.uniform(x0, x1)), float(self.rng.uniform(y0, y1)))
            if self._last is None or math.dist(p, self._last) >= self.min_step_m:
                self._last = p
                return p

    def reset(self) -> None:
        self._last = None


class ExternalGoals:
    """No waypoints of its own: goals arrive through ``WaypointController.set_goal`` (GOAL
    datagrams of a tracking fusion centre); the robot stops at a goal until the next arrives."""

    def next(self) -> None:
        return None

    def reset(self) -> None:
        pass


class WaypointController(ControlLaw):
    """Go to each waypoint in turn; stops (and sets ``finished``) when the source runs out.

    Attributes: ``target`` (current waypoint or None), ``reached`` (waypoints reached so far).
    """

    name = "waypoint"

    def __init__(self, source: WaypointList | RandomWaypoints | ExternalGoals, gains: WaypointGains | None = None) -> None:
        self.source = source
        self.gains = gains if gains is not None else WaypointGains()
        self.reset()

    def reset(self) -> None:
        self.source.reset()
        self.target: tuple[float, float] | None = self.source.next()
        self.finished = self.target is None
        self.reached = 0
        self._integral = 0.0
        self._last_t: float | None = None

    def set_goal(self, x_m: float, y_m: float) -> bool:
        """Drive to (x_m, y_m) now, in place of the current waypoint."""
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            raise ValueError(f"WaypointController.set_goal: expected a finite position, got ({x_m!r}, {y_m!r})")
        if self.target is None or math.dist(self.target, (x_m, y_m)) > 0.0:
            self._integral = 0.0
        self.target = (float(x_m), float(y_m))
        self.finished = False
        return True

    def _advance(self) -> None:
        self.reached += 1
        self.target = self.source.next()
        self.finished = self.target is None
        self._integral = 0.0

    def compute(self, t_s: float, own: Pose, peers: Mapping[int, Pose]) -> Command:
        g = self.gains
        dt = 0.0 if self._last_t is None else max(0.0, t_s - self._last_t)
        self._last_t = t_s
        if self.target is None:
            return STOP
        dx, dy = self.target[0] - own.x_m, self.target[1] - own.y_m
        dist = math.hypot(dx, dy)
        if dist < g.arrive_radius_m:
            self._advance()
            if self.target is None:
                return STOP
            dx, dy = self.target[0] - own.x_m, self.target[1] - own.y_m
            dist = math.hypot(dx, dy)
        err = _wrap(math.atan2(dy, dx) - own.yaw_rad)
        if dist < g.near_radius_m:
            # Close in: reverse if the waypoint is behind, steer on the folded error, no integral.
            reverse = abs(err) > math.pi / 2.0
            folded = _wrap(err + math.pi) if reverse else err
            speed = min(g.v_max_mps, g.k_v_per_s * dist) * abs(math.cos(err))
            omega = _clip(g.k_p_per_s * folded, g.omega_max_radps)
            return Command(-speed if reverse else speed, omega)
        self._integral += err * dt
        if g.k_i_per_s2 > 0.0:
            cap = g.integral_limit_radps / g.k_i_per_s2
            self._integral = _clip(self._integral, cap)
        omega_raw = g.k_p_per_s * err + g.k_i_per_s2 * self._integral
        omega = _clip(omega_raw, g.omega_max_radps)
        if abs(omega_raw) > g.spin_threshold_radps:
            return Command(0.0, omega)
        speed = min(g.v_max_mps, g.k_v_per_s * dist) * max(0.0, math.cos(err))
        return Command(speed, omega)


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


_PARAM_KEYS = {"waypoints", "region", "goals", "cycle", "min_step_m"} | {f.name for f in fields(WaypointGains)}


def waypoint_from_params(params: Mapping[str, object], rng: np.random.Generator | None) -> WaypointController:
    """Build from plain data (a scenario's controller block).

    Exactly one of ``waypoints`` ([[x, y], …], m), ``region`` ([x_min, x_max, y_min, y_max], m;
    needs ``rng``) or ``goals: messages`` (goals set from outside, see ``ExternalGoals``); ``cycle`` (bool, list only, default False); ``min_step_m`` (region only);
    any ``WaypointGains`` field. Unknown keys are an error, not silently ignored.
    """
    unknown = set(params) - _PARAM_KEYS
    if unknown:
        raise ValueError(f"waypoint controller: unknown parameter(s) {sorted(unknown)}; allowed: {sorted(_PARAM_KEYS)}")
    if sum(k in params for k in ("waypoints", "region", "goals")) != 1:
        raise ValueError("waypoint controller: give exactly one of 'waypoints', 'region' or 'goals: messages'")
    gains = WaypointGains(**{k: float(v) for k, v in params.items() if k in {f.name for f in fields(WaypointGains)}})
    if "goals" in params:
        if params["goals"] != "messages":
            raise ValueError(f"waypoint controller: goals must be 'messages' (GOAL datagrams), got {params['goals']!r}")
        if "cycle" in params or "min_step_m" in params:
            raise ValueError("waypoint controller: 'cycle' and 'min_step_m' do not apply to goals: messages")
        return WaypointController(ExternalGoals(), gains)
    if "waypoints" in params:
        if "min_step_m" in params:
            raise ValueError("waypoint controller: 'min_step_m' applies to 'region' only")
        source: WaypointList | RandomWaypoints = WaypointList(
            np.asarray(params["waypoints"], dtype=float), cycle=bool(params.get("cycle", False))
        )
    else:
        if "cycle" in params:
            raise ValueError("waypoint controller: 'cycle' applies to 'waypoints' only (random waypoints never end)")
        if rng is None:
            raise ValueError("waypoint controller: random waypoints ('region') need a numpy Generator")
        region = tuple(float(v) for v in params["region"])  # type: ignore[union-attr]
        if len(region) != 4:
            raise ValueError(f"waypoint controller: region must be [x_min, x_max, y_min, y_max], got {params['region']!r}")
        source = RandomWaypoints(region, rng, min_step_m=float(params.get("min_step_m", 0.0)))  # type: ignore[arg-type]
    return WaypointController(source, gains)


_GAINS = WaypointGains()  # the defaults live with the law


class WaypointParams(BaseModel):
    """`agent.params` of `controller: waypoint`: exactly one of `waypoints`, `region` or `goals`, and any gain."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    waypoints: tuple[tuple[float, float], ...] | None = Field(None, description="Waypoints [[x, y], ...] in the arena frame [m], driven in order.")
    cycle: bool | None = Field(None, description="With `waypoints`: start again after the last (default false: stop there).")
    region: tuple[float, float, float, float] | None = Field(None, description="Random waypoints drawn uniformly in [x_min, x_max, y_min, y_max] [m] from the robot's Generator, forever.")
    min_step_m: float | None = Field(None, ge=0, allow_inf_nan=False, description="With `region`: each new waypoint at least this far from the last [m].")
    goals: Literal["messages"] | None = Field(None, description="`messages`: goals come from GOAL datagrams (a tracking run's sensor robots).")
    v_max_mps: float = Field(_GAINS.v_max_mps, ge=0, allow_inf_nan=False, description="Speed limit [m/s].")
    k_v_per_s: float = Field(_GAINS.k_v_per_s, ge=0, allow_inf_nan=False, description="Speed per metre of distance [1/s]; the robot slows inside v_max / k_v.")
    k_p_per_s: float = Field(_GAINS.k_p_per_s, ge=0, allow_inf_nan=False, description="Turn rate per radian of heading error [1/s] (thesis 2).")
    k_i_per_s2: float = Field(_GAINS.k_i_per_s2, ge=0, allow_inf_nan=False, description="Integral gain on the heading error [1/s^2].")
    integral_limit_radps: float = Field(_GAINS.integral_limit_radps, ge=0, allow_inf_nan=False, description="Cap on the integral term [rad/s] (anti-windup).")
    omega_max_radps: float = Field(_GAINS.omega_max_radps, ge=0, allow_inf_nan=False, description="Turn-rate limit [rad/s].")
    spin_threshold_radps: float = Field(_GAINS.spin_threshold_radps, ge=0, allow_inf_nan=False, description="Above this commanded turn rate the robot turns on the spot [rad/s] (thesis 1.0).")
    arrive_radius_m: float = Field(_GAINS.arrive_radius_m, gt=0, allow_inf_nan=False, description="A waypoint closer than this is reached [m] (thesis 0.0762).")
    near_radius_m: float = Field(_GAINS.near_radius_m, ge=0, allow_inf_nan=False, description="Inside this the robot reverses rather than turning round [m] (thesis 0.1524).")

    @model_validator(mode="after")
    def _one_source(self):
        # The law's own checks (exactly one source, cycle with a list, ...), so they cannot drift.
        waypoint_from_params(self.plain(), np.random.default_rng(0))
        return self

    def plain(self) -> dict:
        """The parameters as the law's plain mapping (unset options left out)."""
        return {k: [list(p) for p in v] if k == "waypoints" else v
                for k, v in self.model_dump(exclude_none=True).items()}


class Waypoint(Controller):
    """The ``waypoint`` plug-in: the go-to-point law on the estimate, its waypoints from the
    scenario (a list, a region drawn from the robot's Generator) or from GOAL datagrams."""

    Params = WaypointParams

    def __init__(self, params, setup: Setup) -> None:
        self.law = waypoint_from_params(params.plain(), setup.rng)

    def step(self, obs: Observation, out: Outputs) -> Command:
        return self.law.compute(obs.t_s, obs.estimate.pose, obs.peers)

    def set_goal(self, x_m: float, y_m: float) -> bool:
        return self.law.set_goal(x_m, y_m)


__all__ = [
    "ExternalGoals",
    "RandomWaypoints",
    "Waypoint",
    "WaypointController",
    "WaypointGains",
    "WaypointList",
    "waypoint_from_params",
]
