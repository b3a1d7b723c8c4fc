"""The ``idle`` controller: always stands still (calibration, spectators, disabled robots)."""

from __future__ import annotations

from collections.abc import Mapping

from testbed.control.base import STOP, Command, Controller, Pose


class IdleController(Controller):
    """Returns a zero command every tick."""

    name = "idle"

    def compute(self, t_s: float, own: Pose, peers: Mapping[int, Pose]) -> Command:
        return STOP
