"""The ``slam`` controller: the planner's ``[v, γ]`` into commands for the firmware.

The SLAM agent hands it each period's decision (``set_plan``): the fixed speed ``v``, the turn
rate ``γ``, and the estimated heading ``φ_0`` at the period's start ``t_0``. Over the period the
robot should turn at ``γ``, i.e. follow the heading ``φ_ref(t) = φ_0 + γ (t − t_0)``; the
firmware turns 85–94 % of a commanded rate (skid-steer scrub, the PI loop's proportional turn),
so the command adds a heading correction on the SLAM estimate's heading::

    v_cmd = v,   ω_cmd = γ + k_heading · wrap(φ_ref(t) − φ̂(t))

Without a plan (before the mission's first step, after its last) it commands a stop. Parameters
come from the scenario's ``slam`` block (``speed_mps``, ``k_heading_per_s``): the agent passes
them as ``context``; ``agent.params`` stays empty.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from testbed.control.base import STOP, Command, ControlLaw, Pose
from testbed.mocap.frames import wrap_angle
from testbed.plugin import Controller, Observation, Outputs, Setup


class SlamController(ControlLaw):
    name = "slam"

    def __init__(self, k_heading_per_s: float = 2.0) -> None:
        if not (math.isfinite(k_heading_per_s) and k_heading_per_s >= 0.0):
            raise ValueError(f"slam controller: k_heading_per_s must be finite and >= 0, got {k_heading_per_s!r}")
        self.k_heading = float(k_heading_per_s)
        self._plan: tuple[float, float, float, float] | None = None  # t0, heading0, gamma, v

    def set_plan(self, t_s: float, heading_rad: float, turn_rate_radps: float, speed_mps: float) -> None:
        """From ``t_s`` on: drive at ``speed_mps`` turning at ``turn_rate_radps`` from ``heading_rad``."""
        self._plan = (float(t_s), float(heading_rad), float(turn_rate_radps), float(speed_mps))

    def stop(self) -> None:
        """No plan any more: stand still."""
        self._plan = None

    def compute(self, t_s: float, own: Pose, peers: Mapping[int, Pose]) -> Command:
        if self._plan is None:
            return STOP
        t0, h0, g, v = self._plan
        ref = h0 + g * (t_s - t0)
        return Command(v, g + self.k_heading * float(wrap_angle(ref - own.yaw_rad)))

    def reset(self) -> None:
        self._plan = None


class Slam(Controller):
    """The ``slam`` plug-in: the SLAM agent's planner drives it through ``set_plan`` / ``stop``.
    Its one parameter is the scenario's ``slam.k_heading_per_s`` (the slam block is where the
    mission's parameters live; ``agent.params`` stays empty)."""

    def __init__(self, params: None, setup: Setup) -> None:
        k = setup.scenario.slam.k_heading_per_s if setup.scenario is not None else 2.0
        self.law = SlamController(float(k))

    def set_plan(self, t_s: float, heading_rad: float, turn_rate_radps: float, speed_mps: float) -> None:
        self.law.set_plan(t_s, heading_rad, turn_rate_radps, speed_mps)

    def stop(self) -> None:
        self.law.stop()

    def step(self, obs: Observation, out: Outputs) -> Command:
        return self.law.compute(obs.t_s, obs.estimate.pose, obs.peers)


def slam_from_params(params: Mapping[str, object], rng=None) -> SlamController:
    """From ``{"context": {"k_heading_per_s": ...}}`` (the agent's, from the slam block); any
    other parameter is an error: the slam block is where they live."""
    params = dict(params)
    context = params.pop("context", None) or {}
    if params:
        raise ValueError(f"slam controller: takes no parameters of its own (they are the scenario's slam block), "
                         f"got {sorted(params)}")
    return SlamController(float(context.get("k_heading_per_s", 2.0)))
