"""Active SLAM on the full stack: the scenario's ``slam`` block as the library's objects, and the
simulator's side (beacon measurements from the truth). The maths is `testbed.slam`."""

from __future__ import annotations

import numpy as np

from ..protocol.codec import BeaconsMsg
from ..slam.models import MotionModel, RangeBearingSensor
from ..slam.planner import CirclePlanner, GreedyPlanner, MultiStepPlanner, Planner, PlanningModel
from ..slam.schedule import SlamSchedule


def sensor(scn) -> RangeBearingSensor:
    s = scn.slam
    return RangeBearingSensor(s.sigma_range_m, s.sigma_bearing_rad, max_range_m=s.max_range_m, fov_rad=s.fov_rad,
                              min_range_m=s.min_range_m)


def planning_model(scn) -> PlanningModel:
    """The planner's model: one step per period T, the odometry noise per period."""
    s = scn.slam
    return PlanningModel(MotionModel(s.period_s, s.sigma_speed_mps, s.sigma_turn_rate_radps), sensor(scn),
                         s.speed_mps, s.turn_rates_radps)


def planner(scn) -> Planner:
    s = scn.slam
    if s.planner == "circle":
        return CirclePlanner(s.circle_turn_rate_radps)
    if s.planner == "greedy":
        return GreedyPlanner(planning_model(scn))
    return MultiStepPlanner(planning_model(scn), horizon_steps=s.horizon_steps)


def schedule(scn) -> SlamSchedule:
    robot = scn.robots[scn.slam_index]
    return SlamSchedule.of(scn.duration_s, robot.agent.settle_s, scn.slam.period_s, scn.physics.control_hz)


def beacons_xy(scn) -> np.ndarray:
    """(M, 2) true beacon positions, arena frame (m), in the scenario's order (= their wire index)."""
    return np.array([b.position_m for b in scn.slam.beacons], dtype=float).reshape(-1, 2)


class BeaconSource:
    """At every mission step, the SLAM robot's range and bearing to each beacon from its true pose,
    with the configured noise, range limits and field of view; seeded, so a lockstep run is
    repeatable (the noise is drawn for every beacon, seen or not, so the stream does not depend on
    the geometry)."""

    def __init__(self, scn, rng: np.random.Generator):
        self.robot = scn.slam_index
        self.sensor = sensor(scn)
        self.beacons = beacons_xy(scn)
        self.schedule = schedule(scn)
        self.rng = rng

    def measure(self, tick: int, t_s: float, poses: np.ndarray) -> BeaconsMsg | None:
        """The BEACONS of ``tick`` (None when no step falls there); poses: (N, 3) true poses at t_s."""
        if self.schedule.step_at(tick) is None:
            return None
        z, seen = self.sensor.simulate(poses[self.robot], self.beacons, self.rng)
        obs = tuple((i, float(z[i, 0]), float(z[i, 1])) for i in range(len(self.beacons)) if seen[i])
        return BeaconsMsg(self.robot, tick, t_s, obs)


def onboard(scn, index: int):
    """The SLAM robot's estimator and planner (a ``testbed.slam.onboard.OnboardSlam``)."""
    from ..slam.onboard import OnboardSlam
    robot = scn.robots[index]
    return OnboardSlam(planning_model(scn), planner(scn), robot.pose, scn.slam.pose_var0, 1.0 / scn.physics.control_hz,
                       robot.model.encoder.counts_per_m, robot.agent.settle_s)
