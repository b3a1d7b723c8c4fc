"""The smallest controller: drive to one point and stop there.

Run it:  testbed run examples/smallest/go_to_point.yaml
Test it: testbed test examples/smallest
"""

import math
from dataclasses import dataclass

from testbed.plugin import STOP, Command, Controller, Observation, Outputs, Setup


@dataclass(frozen=True)
class Params:
    goal_m: tuple[float, float]     # where to go, arena frame [m]
    speed_mps: float = 0.25         # cruise speed [m/s]
    k_turn_per_s: float = 2.0       # turn rate per radian of heading error [1/s]
    arrive_m: float = 0.05          # close enough [m]


class GoToPoint(Controller):
    Params = Params
    scalars = ("distance_m",)       # the series it records: series.robots.<id>.distance_m

    def __init__(self, params: Params, setup: Setup) -> None:
        self.p = params

    def step(self, obs: Observation, out: Outputs) -> Command:
        pose = obs.estimate.pose
        dx, dy = self.p.goal_m[0] - pose.x_m, self.p.goal_m[1] - pose.y_m
        distance = math.hypot(dx, dy)
        out.scalar("distance_m", distance)
        if distance < self.p.arrive_m:
            return STOP
        error = math.remainder(math.atan2(dy, dx) - pose.yaw_rad, math.tau)
        # Slow into the goal and do not drive off sideways while turning.
        v = min(self.p.speed_mps, distance) * max(0.0, math.cos(error))
        return Command(v, self.p.k_turn_per_s * error)
