"""The built-in control laws' own interface and the small value types every controller uses.

A control law is a pure object: ``compute(t_s, own, peers)`` takes the sim time, the robot's own
pose estimate and the latest poses of other robots (all in the arena frame) and returns a
``Command``. Any state it keeps (integrators, the current waypoint) changes only inside
``compute``, so a test can drive it with fixed inputs. The built-in plug-ins
(``testbed.plugin.Controller`` subclasses, e.g. ``testbed.control.waypoint.Waypoint``) hand
their ``Observation`` to such a law; a user's controller need not have one.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Pose:
    """A planar pose in the arena frame: x_m, y_m (m), yaw_rad (rad, counter-clockwise from +x)."""

    x_m: float
    y_m: float
    yaw_rad: float

    def wrapped(self) -> "Pose":
        """The same pose with yaw in (−π, π]."""
        return Pose(self.x_m, self.y_m, math.pi - (math.pi - self.yaw_rad) % (2.0 * math.pi))


@dataclass(frozen=True)
class Command:
    """A unicycle command: forward speed v_mps (m/s) and turn rate omega_radps (rad/s, CCW +)."""

    v_mps: float
    omega_radps: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.v_mps) and math.isfinite(self.omega_radps)):
            raise ValueError(f"Command: v_mps and omega_radps must be finite, got {self.v_mps!r}, {self.omega_radps!r}")


STOP = Command(0.0, 0.0)


class ControlLaw(ABC):
    """Base class of the built-in control laws."""

    #: the plug-in name it runs under
    name: str = ""

    @abstractmethod
    def compute(self, t_s: float, own: Pose, peers: Mapping[int, Pose]) -> Command:
        """The command for this tick.

        t_s: sim time (s). own: this robot's estimate (arena frame).
        peers: robot id → latest pose of the other robots (may be empty).
        """

    def reset(self) -> None:
        """Forget internal state (integrators, progress); default: nothing to forget."""

    def set_goal(self, x_m: float, y_m: float) -> bool:
        """A new goal position from outside (a GOAL datagram of the fusion centre), arena frame;
        returns False when this controller takes no goals (the default)."""
        return False

    def coverage_map(self):
        """The controller's own cumulative coverage map (a ``testbed.coverage.CoverageMap``) for
        the recording, or None for controllers that keep none (the default)."""
        return None
