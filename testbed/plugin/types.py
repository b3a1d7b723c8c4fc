"""The values a plug-in receives and returns (plug-in API version 1).

All frozen dataclasses with units in their field names, arena frame (x along the arena's
width, y along its height, yaw counter-clockwise from +x). They carry no behaviour and no
references into the run, so a unit test builds them by hand.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..control.base import STOP, Command, Pose

#: Why an estimate says the robot must not move (None: it may).
HaltCause = Literal["mocap_stale", "mocap_lost"]


@dataclass(frozen=True, slots=True)
class Estimate:
    """What an estimator believes about its robot.

    - pose: the estimate (arena frame; yaw may be unwrapped, i.e. outside (-pi, pi]).
    - covariance: 3 x 3 covariance of [x_m, y_m, yaw_rad] [m^2, m rad, rad^2].
    - valid: False until the estimate is a pose at all (before the first mocap fix).
    - calibrating: the robot must stand still (e.g. while the gyro zero is calibrated).
    - halt: the estimate is not good enough to move on (``"mocap_stale"``, ``"mocap_lost"``), or None.
    """

    pose: Pose
    covariance: np.ndarray
    valid: bool = True
    calibrating: bool = False
    halt: HaltCause | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.pose, Pose):
            raise TypeError(f"Estimate: pose must be a testbed.plugin.Pose, got {type(self.pose).__name__}")
        cov = self.covariance
        if type(cov) is not np.ndarray or cov.dtype != np.float64:
            cov = np.asarray(cov, dtype=float)
        if cov.shape != (3, 3):
            raise ValueError(f"Estimate: covariance must be 3 x 3, got shape {cov.shape}")
        if self.halt not in (None, "mocap_stale", "mocap_lost"):
            raise ValueError(f"Estimate: halt must be None, 'mocap_stale' or 'mocap_lost', got {self.halt!r}")
        object.__setattr__(self, "covariance", cov)


@dataclass(frozen=True, slots=True)
class Odometry:
    """The robot's own sensors at one control tick (the SENSOR datagram).

    - left_counts, right_counts: cumulative encoder counts per side since the start.
    - left_mps, right_mps: wheel speeds from the counts since the previous tick [m/s] (0 at the first);
      quantised in steps of 1 / (counts_per_m * dt), 0.16 m/s with the thesis's 193 counts per
      foot at 100 Hz: average them over ticks, or use the counts, for a speed.
    - gyro_radps: the z-gyro samples since the previous tick [rad/s], oldest first (biased, noisy).
    """

    left_counts: int
    right_counts: int
    left_mps: float
    right_mps: float
    gyro_radps: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class Observation:
    """Everything a controller gets at one control tick.

    - t_s: sim time [s] of the tick; step: the control tick k, counted from 0 at the run's start
      (t_s = k / control_hz). Ticks on which the robot is held still (see ``Controller``)
      reach no ``step`` call, so k can jump: a controller that integrates uses t_s, not a
      count of its calls.
    - estimate: the robot's own estimate (from its estimator).
    - mocap: its own mocap pose accepted this tick (arena frame), None when no new one was.
    - odometry: this tick's encoders and gyro.
    - peers: robot index -> latest known pose of the other robots (``Setup.world.robots[j].id``
      names robot j): their entries of the mocap frames, and, for a controller whose class
      sets ``uses_peers = True``, the estimates the other agents share (STATE).
    """

    t_s: float
    step: int
    estimate: Estimate
    mocap: Pose | None
    odometry: Odometry
    peers: Mapping[int, Pose]


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A static cylinder: id, centre (x_m, y_m) and radius_m [m]."""

    id: str
    x_m: float
    y_m: float
    radius_m: float


@dataclass(frozen=True, slots=True)
class RobotLimits:
    """A robot's firmware limits: the command is saturated to ``|v| <= v_max_mps`` [m/s] and
    ``|omega| <= omega_max_radps`` [rad/s]; track_width_eff_m [m] converts omega into a wheel-speed
    difference; counts_per_m: encoder counts per metre of wheel travel."""

    v_max_mps: float
    omega_max_radps: float
    track_width_eff_m: float
    counts_per_m: float


@dataclass(frozen=True, slots=True)
class RobotInfo:
    """One robot of the run: its scenario id, index (the protocol's robot index), role, what
    drives it (agent, external, script, idle), its initial pose, its limits and its coverage
    sensing (peak [units/s], radius_m [m])."""

    id: str
    index: int
    role: str
    drive: str
    initial_pose: Pose
    limits: RobotLimits
    sensing_peak: float
    sensing_radius_m: float


@dataclass(frozen=True, slots=True)
class World:
    """What is known of the run before it starts: the arena [width, height] [m] with its
    corner at the origin, the obstacles, every robot (by index) and the control rate [Hz]."""

    arena_m: tuple[float, float]
    obstacles: tuple[Obstacle, ...]
    robots: tuple[RobotInfo, ...]
    control_hz: float

    def robot(self, key: int | str) -> RobotInfo:
        """A robot by index or by id."""
        if isinstance(key, int):
            return self.robots[key]
        for r in self.robots:
            if r.id == key:
                return r
        raise KeyError(f"no robot {key!r}; robots: {[r.id for r in self.robots]}")


@dataclass(frozen=True)
class Setup:
    """What a plug-in's constructor gets besides its parameters.

    - robot: its own robot (also ``world.robots[robot.index]``).
    - world: the arena, the obstacles, every robot.
    - rng: its own numpy Generator, seeded from the scenario (the only randomness a plug-in should use).
    - scenario: the resolved scenario (``testbed.scenario.Scenario``) for what the typed fields do
      not carry, or None where it is not known (a unit test). Its layout is the scenario
      schema's, which is not versioned with this API: prefer the typed fields.
    """

    robot: RobotInfo
    world: World
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    scenario: Any = None


def hand_made_world(arena_m: tuple[float, float] = (5.0, 5.0), robots: int = 1, control_hz: float = 100.0,
                    obstacles: tuple[Obstacle, ...] = ()) -> World:
    """A World for a unit test: ``robots`` robots r0, r1, ... on a line, default limits."""
    limits = RobotLimits(v_max_mps=0.5, omega_max_radps=3.0, track_width_eff_m=0.29, counts_per_m=193.0 / 0.3048)
    infos = tuple(RobotInfo(f"r{i}", i, "robot", "agent", Pose(0.5 + i, 0.5, 0.0), limits, 12.0, 0.25)
                  for i in range(robots))
    return World(tuple(float(v) for v in arena_m), tuple(obstacles), infos, float(control_hz))


def finite_command(value: object, who: str) -> Command:
    """``value`` if it is a usable Command; otherwise a TypeError / ValueError naming ``who``."""
    if not isinstance(value, Command):
        raise TypeError(f"{who} returned {type(value).__name__} {value!r}, not a testbed.plugin.Command")
    v, w = value.v_mps, value.omega_radps
    if type(v) is float and type(w) is float and math.isfinite(v) and math.isfinite(w):
        return value  # the common case, without the slower checks below
    if not all(isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x) for x in (v, w)):
        raise ValueError(f"{who} returned a Command with non-finite or non-numeric values ({v!r}, {w!r})")
    return value


__all__ = ["STOP", "Command", "Estimate", "HaltCause", "Observation", "Obstacle", "Odometry", "Pose", "RobotInfo",
           "RobotLimits", "Setup", "World", "finite_command", "hand_made_world"]
