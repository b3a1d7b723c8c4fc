"""The Robotarium's published robot limits and submission checks, as pure functions.

Written from the Robotarium's public API documentation (its Python simulator 2.x, the
`ARobotarium` constants and the checks its `debug()` reports): the unicycle <-> wheel-speed
maps, the actuator threshold, and the three per-iteration checks a submission is held to. No
PyBullet, no sockets: the testbed's front end (``testbed.robotarium.api``) feeds them the
physics' truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Limits:
    """The Robotarium robot's geometry and limits [m, m/s, rad/s]."""

    wheel_radius_m: float = 0.016
    base_length_m: float = 0.11          # wheel separation
    robot_diameter_m: float = 0.11
    max_linear_mps: float = 0.2
    collision_diameter_m: float = 0.135  # two robots closer than this (centre to centre) collide
    collision_offset_m: float = 0.025    # the collision circle sits this far ahead of the axle centre
    boundaries: tuple[float, float, float, float] = (-1.6, 1.6, -1.0, 1.0)  # x_min, x_max, y_min, y_max

    @property
    def max_wheel_radps(self) -> float:
        return self.max_linear_mps / self.wheel_radius_m

    @property
    def max_angular_radps(self) -> float:
        return 2.0 * (self.wheel_radius_m / self.robot_diameter_m) * self.max_wheel_radps


def uni_to_wheels(dxu: np.ndarray, lim: Limits) -> np.ndarray:
    """(2, N) unicycle [v; omega] -> (2, N) wheel speeds [left; right] [rad/s]."""
    r, l = lim.wheel_radius_m, lim.base_length_m
    v, w = dxu[0], dxu[1]
    return np.vstack([(2.0 * v - l * w) / (2.0 * r), (2.0 * v + l * w) / (2.0 * r)])


def wheels_to_uni(wheels: np.ndarray, lim: Limits) -> np.ndarray:
    """(2, N) wheel speeds [left; right] -> (2, N) unicycle [v; omega]."""
    r, l = lim.wheel_radius_m, lim.base_length_m
    return np.vstack([r / 2.0 * (wheels[0] + wheels[1]), r / l * (wheels[1] - wheels[0])])


def threshold(dxu: np.ndarray, lim: Limits) -> np.ndarray:
    """Each wheel's speed clipped to the motor's limit, as the Robotarium does before it drives
    the robots: a command beyond the limits keeps its sign per wheel, not its curvature."""
    wheels = uni_to_wheels(dxu, lim)
    return wheels_to_uni(np.clip(wheels, -lim.max_wheel_radps, lim.max_wheel_radps), lim)


@dataclass(frozen=True)
class IterationErrors:
    """What one iteration broke, counted as the Robotarium counts them."""

    outside_boundaries: int   # 1 if any robot's centre is outside the arena
    too_close: int            # the pairs of robots inside the collision diameter
    actuator_limits: int      # 1 if any commanded wheel speed exceeds the limit


def iteration_errors(poses: np.ndarray, dxu: np.ndarray, lim: Limits) -> IterationErrors:
    """The Robotarium's three checks on one iteration: (3, N) poses [x; y; theta] and the
    (2, N) velocities the script set (before thresholding)."""
    x, y, th = poses
    b = lim.boundaries
    outside = bool(np.any((x < b[0]) | (x > b[1]) | (y < b[2]) | (y > b[3])))
    centres = poses[:2] + lim.collision_offset_m * np.vstack([np.cos(th), np.sin(th)])
    d = np.linalg.norm(centres[:, :, None] - centres[:, None, :], axis=0)
    iu = np.triu_indices(poses.shape[1], 1)
    close = int(np.count_nonzero(d[iu] <= lim.collision_diameter_m))
    over = bool(np.any(np.abs(uni_to_wheels(dxu, lim)) > lim.max_wheel_radps))
    return IterationErrors(int(outside), close, int(over))


def random_poses(n: int, rng: np.random.Generator, spacing_m: float = 0.3, width_m: float = 2.75,
                 height_m: float = 1.75, tries: int = 10000) -> np.ndarray:
    """(3, n) poses drawn uniformly in a width x height rectangle centred on the origin, every
    pair at least spacing_m apart, headings uniform in [-pi, pi): the initial conditions a
    script gets when it gives none."""
    out = np.empty((3, 0))
    for _ in range(tries):
        if out.shape[1] == n:
            return out
        p = np.array([rng.uniform(-width_m / 2, width_m / 2), rng.uniform(-height_m / 2, height_m / 2),
                      rng.uniform(-np.pi, np.pi)])
        if out.shape[1] == 0 or np.min(np.hypot(out[0] - p[0], out[1] - p[1])) >= spacing_m:
            out = np.hstack([out, p[:, None]])
    raise ValueError(f"cannot place {n} robots {spacing_m} m apart in {width_m} m x {height_m} m")
