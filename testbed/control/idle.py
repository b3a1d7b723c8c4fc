"""The ``idle`` controller: always stands still (calibration, spectators, disabled robots)."""

from __future__ import annotations

from collections.abc import Mapping

from testbed.control.base import STOP, Command, ControlLaw, Pose
from testbed.plugin import Controller, Observation, Outputs


class IdleController(ControlLaw):
    """Returns a zero command every tick."""

    name = "idle"

    def compute(self, t_s: float, own: Pose, peers: Mapping[int, Pose]) -> Command:
        return STOP


class Idle(Controller):
    """The ``idle`` plug-in: stands still every tick; takes no parameters."""

    def step(self, obs: Observation, out: Outputs) -> Command:
        return STOP
