"""Plug-ins a user might write, some of them wrong on purpose: the plug-in tests name them by
import path (`lab_plugins:Name`, with this folder on python_path)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict

from testbed.plugin import STOP, Command, Controller, Estimator, Observation, Outputs, Setup
from testbed.estimation.fusion import ThesisFusion


@dataclass(frozen=True)
class FailParams:
    at_s: float = 2.0
    how: Literal["raise", "nan", "type"] = "raise"


class FailsAt(Controller):
    """Drives forward, then fails at `at_s`: raises, returns NaN, or returns a tuple."""

    Params = FailParams

    def __init__(self, params: FailParams, setup: Setup) -> None:
        self.p = params

    def step(self, obs: Observation, out: Outputs) -> Command:
        if obs.t_s >= self.p.at_s:
            if self.p.how == "raise":
                return self.divide(1.0, 0.0)
            if self.p.how == "nan":
                return Command(math.nan, 0.0)
            return (0.1, 0.0)  # type: ignore[return-value]
        return Command(0.15, 0.0)

    def divide(self, a: float, b: float) -> Command:
        return Command(a / b, 0.0)  # the line a fault report must name


class SlowParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    sleep_s: float
    every: int = 1


class Slow(Controller):
    """Takes `sleep_s` of wall time on every `every`-th step: a controller slower than a tick.
    Records how many slow steps it took (`slow_steps`)."""

    Params = SlowParams
    scalars = ("slow_steps",)

    def __init__(self, params: SlowParams, setup: Setup) -> None:
        self.p, self.n, self.slow = params, 0, 0

    def step(self, obs: Observation, out: Outputs) -> Command:
        self.n += 1
        if self.n % self.p.every == 0:
            time.sleep(self.p.sleep_s)  # noqa: the point of this plug-in
            self.slow += 1
        out.scalar("slow_steps", self.slow)
        return Command(0.1, 0.0)


class BadInit(Controller):
    def __init__(self, params, setup: Setup) -> None:
        raise RuntimeError("calibration table not found")

    def step(self, obs, out):
        return STOP


class Recorder(Controller):
    """Records a scalar every tick and a shape of each kind."""

    scalars = ("phase", "speed_seen_mps")

    def step(self, obs: Observation, out: Outputs) -> Command:
        out.scalar("phase", obs.step % 100)
        out.scalar("speed_seen_mps", 0.5 * (obs.odometry.left_mps + obs.odometry.right_mps))
        p = obs.estimate.pose
        out.points("me", [[p.x_m, p.y_m]])
        out.line_strip("ahead", [[p.x_m, p.y_m], [p.x_m + math.cos(p.yaw_rad), p.y_m + math.sin(p.yaw_rad)]])
        if obs.step % 50 == 0:
            out.grid("field", np.arange(12.0).reshape(3, 4), (0.0, 2.0, 0.0, 1.5))
        return Command(0.1, 0.2)


class ShadowsASeries(Controller):
    scalars = ("x_m",)

    def step(self, obs, out):
        return STOP


class Future(Controller):
    api_version = 99

    def step(self, obs, out):
        return STOP


class EstimatorFailsAt(ThesisFusion):
    """The thesis filter, until its correct() raises at 3 s."""

    def correct(self, t_s, mocap):
        if t_s >= 3.0:
            raise FloatingPointError("covariance lost positive definiteness")
        return super().correct(t_s, mocap)


class NoEstimate(Estimator):
    """Forgets to implement estimate(): refused at load."""

    def predict(self, t_s, odometry):
        pass

    def correct(self, t_s, mocap):
        return False


def not_a_class(obs):
    return STOP
