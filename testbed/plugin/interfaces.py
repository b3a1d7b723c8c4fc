"""The two plug-in interfaces: ``Controller`` and ``Estimator`` (plug-in API version 1).

A plug-in is a class that subclasses one of them. Its parameters are declared in ``Params`` (a
pydantic model or a dataclass): the scenario's ``agent.params`` (``agent.estimator_params``) are
validated against it when the scenario loads, each problem under its scenario path, and the
constructor receives the validated instance. The objects are pure: no sockets, no clock of their
own, no globals; the host (an agent process, an in-process run, the SDK, a unit test) calls them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

from .outputs import Outputs
from .types import Command, Estimate, Observation, Odometry, Pose, Setup

#: The plug-in API this testbed speaks. A class states the version it was written for in
#: ``api_version``; a class written for another version is refused when the scenario loads.
API_VERSION = 1


class _Plugin(ABC):
    #: The plug-in API version the class was written for.
    api_version: ClassVar[int] = API_VERSION
    #: Its parameters: a pydantic BaseModel or a dataclass; None takes no parameters.
    Params: ClassVar[type | None] = None
    #: False: `testbed validate` checks the parameters only and does not build the object
    #: (for a constructor too costly to run at every load, whose Params check everything).
    construct_on_validate: ClassVar[bool] = True

    def __init__(self, params: Any, setup: Setup) -> None:
        """params: an instance of ``Params`` (None when Params is None); setup: its robot, the
        world and its seeded Generator."""


class Controller(_Plugin):
    """A robot's controller: one ``step`` per control tick, a Command out.

    ``step`` is called on every tick on which the robot may move: not while the estimator says
    the robot must stand still (calibrating, or ``Estimate.halt``), when the agent commands a
    stop itself. An exception raised in ``step``, or a return value that is not a finite
    Command, stops the robot for the rest of the run and is reported (see the docs).
    """

    #: The controller reads the other robots' shared estimates: the other agents then send it
    #: their STATE (each datagram wakes a process, so controllers that do not say so get none).
    uses_peers: ClassVar[bool] = False
    #: Names of the scalar time series it records through ``Outputs.scalar``.
    scalars: ClassVar[tuple[str, ...]] = ()

    @abstractmethod
    def step(self, obs: Observation, out: Outputs) -> Command:
        """This tick's command (forward speed, turn rate; the firmware saturates it)."""

    def set_goal(self, x_m: float, y_m: float) -> bool:
        """A goal from outside (a tracking run's GOAL datagrams); False: this controller takes none."""
        return False

    def coverage_map(self):
        """A ``testbed.coverage.CoverageMap`` for the recording's per-robot heat map, or None."""
        return None


class Estimator(_Plugin):
    """A robot's estimator: odometry in at every tick, its own mocap poses when they come.

    Per tick the host calls ``predict`` with the tick's odometry, then ``correct`` once per mocap
    packet due (in order), then ``estimate``. An exception stops the robot for the rest of the
    run and is reported, as for a controller.
    """

    @abstractmethod
    def predict(self, t_s: float, odometry: Odometry) -> None:
        """Advance to sim time ``t_s`` [s] with the tick's encoders and gyro."""

    @abstractmethod
    def correct(self, t_s: float, mocap: Pose | None) -> bool:
        """A mocap packet at ``t_s``: the robot's own pose (arena frame), or None when the packet
        did not carry a usable one (untracked, dropped). True when it changed the estimate."""

    @abstractmethod
    def estimate(self, t_s: float) -> Estimate:
        """The estimate at ``t_s`` (after this tick's predict and corrections)."""

    def counters(self) -> Mapping[str, int]:
        """Counts the run reports (TELEMETRY): any of ``yaw_rejections``, ``gate_rejections``,
        ``relocks``, ``mocap_unusable``; missing ones are 0."""
        return {}
