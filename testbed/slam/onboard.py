"""The SLAM robot's own estimator and planner, as its agent runs them (pure: no sockets, no physics).

Per control tick the agent gives it the tick's odometry (cumulative encoder counts and the gyro
samples since the previous tick); once per SLAM period the beacons measured at that tick. From
them:

- **odometry → prediction.** ``v`` is the encoders' mean side speed over the tick and ``γ`` the
  gyro's mean rate less its zero (calibrated standing still for ``settle_s``, as the thesis
  robots did; the robot must not move meanwhile). Each tick is one EKF prediction (S 5)–(S 6)
  with the process model (S 18) over the tick's length ``dt``, so the estimate follows the real
  arc; the odometry noise is given per SLAM period ``T`` (``σ_v``, ``σ_γ``, what the planner's
  model uses) and scaled to ``σ·√(T/dt)`` per tick, so that a period's accumulated variance is the
  period model's. A dead-reckoning pose is integrated from the same ``v``, ``γ`` for comparison.
- **beacons → update.** All of a period's observations in one update (S 7)–(S 9); a beacon seen
  for the first time is mapped from that observation (its range must be > 0: a Gaussian range
  near a close beacon can read ≤ 0, and that beacon then waits for its next observation).
- **plan.** After the update, the planner's decision for the steps left: the turn rate ``γ`` for
  the next period, its predicted objective and the planned sequence (for the recording).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..estimation.odometry import EncoderOdometry, GyroCalibrator
from .ekf import BeaconObservation, SlamEKF, SlamEstimate
from .errors import SlamArgumentError
from .models import MotionModel, RangeBearingSensor
from .planner import Planner, PlanResult, PlanningModel

__all__ = ["OnboardSlam", "Decision", "planned_path"]


def planned_path(pose, turn_rates_radps: Sequence[float], motion: MotionModel, speed_mps: float) -> np.ndarray:
    """(K + 1, 3) poses a plan's K turn rates lead to from ``pose`` at ``speed_mps``, one step of
    ``motion`` each (the noise-free process model (S 18) the planner assumes)."""
    out = [np.asarray(pose, dtype=float)]
    for g in turn_rates_radps:
        out.append(motion.step(out[-1], speed_mps, float(g)))
    return np.array(out)


@dataclass(frozen=True)
class Decision:
    """One planning decision: the planner's result and its wall time (s)."""

    plan: PlanResult
    plan_time_s: float

    @property
    def turn_rate_radps(self) -> float:
        return self.plan.turn_rate_radps


class OnboardSlam:
    """EKF-SLAM on wheel odometry, gyro and beacon observations, with a planner.

    Args:
        model: the planning model: its motion model's ``dt_s`` is the SLAM period ``T`` and its
            noise the odometry noise per period; its sensor is the beacon sensor.
        planner: a :class:`~testbed.slam.planner.Planner` built on the same model.
        pose0: (3,) the known start pose ``[x_m, y_m, φ_rad]`` (arena frame).
        pose_var0: (3,) prior pose variances (m², m², rad²).
        tick_s: the control period (s): the nominal odometry interval.
        counts_per_m: encoder counts per metre of wheel travel.
        settle_s: gyro calibration standing still at the start (s).
    """

    def __init__(self, model: PlanningModel, planner: Planner, pose0, pose_var0, tick_s: float,
                 counts_per_m: float, settle_s: float) -> None:
        if not isinstance(model, PlanningModel) or not isinstance(planner, Planner):
            raise SlamArgumentError("OnboardSlam: needs a PlanningModel and a Planner")
        if not (tick_s > 0 and math.isfinite(tick_s)):
            raise SlamArgumentError(f"OnboardSlam: tick_s must be a finite number > 0, got {tick_s!r}")
        self.model, self.planner, self.tick_s = model, planner, float(tick_s)
        self.sensor: RangeBearingSensor = model.sensor
        self._motions: dict[int, MotionModel] = {}
        pose0 = np.asarray(pose0, dtype=float)
        self.ekf = SlamEKF(self._motion(1), self.sensor, pose0, np.diag(np.asarray(pose_var0, dtype=float)))
        self.dead_reckoning = pose0.copy()
        self.odometry = EncoderOdometry(counts_per_m)
        self.gyro = GyroCalibrator(settle_s=settle_s)
        self.last_t_s: float | None = None
        self.v_mps = 0.0
        self.turn_rate_radps = 0.0
        self.predictions = 0
        self.updates = 0
        self.deferred_initialisations = 0  # first observations with a range <= 0, left for later

    def _motion(self, ticks: int) -> MotionModel:
        """The process model over ``ticks`` control periods, its noise scaled from the period's."""
        m = self._motions.get(ticks)
        if m is None:
            dt = ticks * self.tick_s
            scale = math.sqrt(self.model.motion.dt_s / dt)
            m = MotionModel(dt, self.model.motion.sigma_speed_mps * scale, self.model.motion.sigma_turn_rate_radps * scale)
            self._motions[ticks] = m
        return m

    @property
    def calibrating(self) -> bool:
        """True until the gyro zero is calibrated; the robot must stand still meanwhile."""
        return not self.gyro.done

    @property
    def estimate(self) -> SlamEstimate:
        return self.ekf.estimate

    def add_odometry(self, t_s: float, left_counts: float, right_counts: float,
                     gyro_radps: float | Sequence[float]) -> None:
        """One tick's odometry at sim time ``t_s`` (s): cumulative counts per side, the z-gyro
        samples since the previous call (rad/s; their mean is used)."""
        rate = float(np.mean(gyro_radps)) if np.size(gyro_radps) else 0.0
        v = self.odometry.update(t_s, left_counts, right_counts)
        last, self.last_t_s = self.last_t_s, t_s
        if self.calibrating:
            self.gyro.add(t_s, rate)
            self.v_mps = self.turn_rate_radps = 0.0
            return
        self.v_mps, self.turn_rate_radps = v, self.gyro.corrected(rate)
        if last is None or not t_s > last:
            return
        ticks = max(1, round((t_s - last) / self.tick_s))
        motion = self._motion(ticks)
        self.ekf.motion = motion
        self.ekf.predict(self.v_mps, self.turn_rate_radps)
        self.dead_reckoning = motion.step(self.dead_reckoning, self.v_mps, self.turn_rate_radps)
        self.predictions += 1

    def add_beacons(self, observations: Sequence[tuple[int, float, float]]) -> SlamEstimate:
        """One period's observations ``(beacon_id, range_m, bearing_rad)``: the EKF update."""
        mapped = set(self.estimate.beacon_ids)
        obs = []
        for b, r, th in observations:
            if int(b) not in mapped and not r > 0.0:
                self.deferred_initialisations += 1
                continue
            obs.append(BeaconObservation(int(b), float(r), float(th)))
        self.updates += 1
        return self.ekf.update(obs)

    def plan(self, steps_left: int) -> Decision:
        """The planner's decision from the current estimate with ``steps_left`` periods to go."""
        t0 = time.perf_counter()
        result = self.planner.plan(self.estimate, steps_left)
        return Decision(result, time.perf_counter() - t0)

