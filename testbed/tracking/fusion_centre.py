"""The fusion centre of a sensor team (Z §VII): one EKF on the target, one plan per period.

Pure (no sockets): a process feeds it, every period δt, the measurements its sensors took at
time t_k and the sensors' poses at t_k; it returns the estimate x̂(k|k) with its covariance and
every sensor's next sensing location, planned on the prediction x̂(k+1|k).

The scenario's initial estimate is the prior at t_0, so the first measurements update it (on
the full stack the fusion centre knows no sensor pose at t_0, before the first mocap frame, so
the first fused period is the second; the reported initial error is the prior's). A
sensor that did not detect the target this period is planned as one that will not see it
(κ = 0): it closes in within its constraints (Z Remark 2). A sensor whose pose is unknown (no
mocap yet) is neither fused nor planned.

Both halves of a period are linear in the number of sensors M: the update is the EKF's
information form (one small term per sensor, :func:`~testbed.tracking.ekf.information_update`),
the plan one compiled GSR call.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .ekf import Observation, TargetEKF
from .models import SensorModel
from .planner import plan_from_ekf

__all__ = ["SensorSpec", "FusionStep", "FusionCentre"]


@dataclass(frozen=True)
class SensorSpec:
    """One sensor robot as the fusion centre sees it: its measurement model, its minimum
    distance to the target rho_m (m) and its speed limit v_max_mps (m/s).

    The planner keeps ``rho_m`` about the *predicted* target, which the true target is not, and
    the robot is not at its planned point when the target gets there: the paper's footnote asks
    for a larger safety distance for both. ``margin_sigmas`` enlarges the keep-out by that many
    standard deviations of the prediction's position (its largest axis), ``margin_lag`` by how
    far the robot was from the last goal it was sent when the next plan is made (its lag). Both
    0 / False: the paper's planner, rho alone."""

    model: SensorModel
    rho_m: float
    v_max_mps: float
    margin_sigmas: float = 0.0
    margin_lag: bool = False


@dataclass(frozen=True)
class FusionStep:
    """The outcome of one period.

    t_s: measurement time t_k (s). x: (4,) x̂(k|k). P: (4, 4) its covariance. goals: sensor
    index -> (2,) next sensing location (arena frame, m). objective: the plan's predicted
    tr(P_pp(k+1|k+1)) (m²). n_observations: measurements fused. keepout_m: each planned
    sensor's keep-out radius, rho plus its margins (m).
    """

    t_s: float
    x: np.ndarray
    P: np.ndarray
    goals: dict[int, np.ndarray]
    objective: float
    n_observations: int
    keepout_m: dict[int, float] | None = None  # sensor index -> the keep-out radius planned with


class FusionCentre:
    def __init__(self, sensors: Mapping[int, SensorSpec], x0, P0, period_s: float, q: float,
                 method: str = "gsr", rng: np.random.Generator | None = None):
        if not sensors:
            raise ValueError("FusionCentre: needs at least one sensor")
        self.sensors = dict(sensors)
        self.period_s = float(period_s)
        self.method = method
        self.rng = rng
        self.ekf = TargetEKF(np.asarray(x0, dtype=float), np.asarray(P0, dtype=float), self.period_s, q)
        self.last_goals: dict[int, np.ndarray] = {}

    def step(self, t_s: float, measurements: Mapping[int, np.ndarray | None],
             sensor_poses: Mapping[int, np.ndarray]) -> FusionStep:
        """measurements: sensor index -> z ([d, θ], [d] or [θ] as its model says) or None (not
        detected). sensor_poses: sensor index -> (3,) [x, y, yaw] at t_s."""
        obs = []
        for i, z in sorted(measurements.items()):
            if z is not None and i in sensor_poses and i in self.sensors:
                obs.append(Observation(self.sensors[i].model, np.asarray(sensor_poses[i], dtype=float), np.asarray(z, dtype=float)))
        self.ekf.update(obs)
        x, P = self.ekf.x, self.ekf.P
        self.ekf.predict()
        planned = [i for i in sorted(self.sensors) if i in sensor_poses]
        goals: dict[int, np.ndarray] = {}
        objective = float(np.trace(self.ekf.position_cov))
        if planned:
            specs = [self.sensors[i] for i in planned]
            xy = np.array([np.asarray(sensor_poses[i], dtype=float)[:2] for i in planned])
            visible = np.array([measurements.get(i) is not None for i in planned])
            keepout = self.keepout(planned, xy)
            plan = plan_from_ekf(self.ekf, xy, [s.v_max_mps * self.period_s for s in specs], [keepout[i] for i in planned],
                                 [s.model for s in specs], visible=visible, method=self.method, rng=self.rng)
            goals = {i: plan.positions[k] for k, i in enumerate(planned)}
            objective = plan.objective
        else:
            keepout = {}
        self.last_goals = {**self.last_goals, **goals}
        return FusionStep(float(t_s), x, P, goals, objective, len(obs), keepout)

    def keepout(self, planned: list[int], xy: np.ndarray) -> dict[int, float]:
        """Each planned sensor's keep-out radius about the prediction: rho plus its margins
        (``SensorSpec``), from the predicted covariance and the sensors' positions ``xy`` now."""
        sigma = float(np.sqrt(max(np.linalg.eigvalsh(self.ekf.position_cov)[-1], 0.0)))
        out = {}
        for k, i in enumerate(planned):
            s = self.sensors[i]
            lag = float(np.hypot(*(self.last_goals[i] - xy[k]))) if s.margin_lag and i in self.last_goals else 0.0
            out[i] = s.rho_m + s.margin_sigmas * sigma + lag
        return out
