"""Open-loop scripts of (duration, v, omega) segments: calibration runs and simple tests."""

from __future__ import annotations

import bisect

import numpy as np


class ScriptDrive:
    """Hold each segment's (v, omega) for its duration, then command a stop (0, 0)."""

    def __init__(self, segments):
        self.ends_s = list(np.cumsum([s.duration_s for s in segments]))
        self.commands = [(s.v_mps, s.omega_radps) for s in segments]

    def command(self, t_s: float) -> tuple[float, float]:
        """(v [m/s], omega [rad/s]) at time t_s. Segment k holds on [end_{k-1}, end_k)."""
        k = bisect.bisect_right(self.ends_s, t_s)
        return self.commands[k] if k < len(self.commands) else (0.0, 0.0)


class IdleDrive:
    """Always commands a stop (fresh, so the watchdog never trips)."""

    def command(self, t_s: float) -> tuple[float, float]:
        return (0.0, 0.0)


def make_drive(robot):
    """The drive a scenario robot asks for."""
    if robot.drive == "script":
        return ScriptDrive(robot.script)
    return IdleDrive()
