"""Extended Kalman filter on the target state (Z §III-A, §III-C).

Built on :class:`filterpy.kalman.ExtendedKalmanFilter`; this module adds what the tracking problem
needs on top: a constant-velocity model, one update with a *heterogeneous* set of observations
(distance, bearing or both from each sensor, stacked), and a bearing innovation wrapped to
(−π, π] so that a target seen across the ±π cut does not produce a 2π residual.

An agent runs, every δt: ``ekf.predict()``, then plans with ``ekf.position``/``ekf.position_cov``
(the prediction ``p̂_T(k+1|k)``, ``P_pp(k+1|k)``), moves, and calls ``ekf.update(observations)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from ._checks import vector
from .errors import TrackingArgumentError
from .models import (
    STATE_DIM,
    SensorModel,
    constant_velocity_model,
    measure,
    measurement_jacobian,
    measurement_noise,
    wrap_angle,
)

__all__ = ["Observation", "TargetEKF"]


@dataclass(frozen=True)
class Observation:
    """One sensor's measurement at one time step.

    Attributes:
        sensor: what the sensor measures and its noise.
        sensor_pose: (3,) ``[x_m, y_m, heading_rad]``, known (Z §III: sensor poses are known).
        z: ``(sensor.dim,)`` measured ``[d_m, θ_rad]``, ``[θ_rad]`` or ``[d_m]``.
    """

    sensor: SensorModel
    sensor_pose: np.ndarray
    z: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.sensor, SensorModel):
            raise TrackingArgumentError(
                f"Observation: sensor must be a SensorModel, got {type(self.sensor).__name__}"
            )
        object.__setattr__(
            self, "sensor_pose", vector("Observation", "sensor_pose", self.sensor_pose, 3)
        )
        object.__setattr__(self, "z", vector("Observation", "z", self.z, self.sensor.dim))


class TargetEKF:
    """EKF on ``x_T = [x, y, ẋ, ẏ]`` with the constant-velocity model (Z 66).

    Args:
        x0: (4,) initial estimate ``x̂_T(0|0)`` (m, m, m/s, m/s).
        P0: (4, 4) initial covariance, symmetric positive definite.
        dt_s: time step δt in seconds.
        q: acceleration noise intensity in m²/s³.
    """

    def __init__(self, x0, P0, dt_s: float, q: float) -> None:
        x0 = vector("TargetEKF", "x0", x0, STATE_DIM)
        P0 = np.asarray(P0, dtype=float)
        if P0.shape != (STATE_DIM, STATE_DIM) or not np.all(np.isfinite(P0)):
            raise TrackingArgumentError(
                f"TargetEKF: P0 must be a finite (4, 4) matrix, got shape {P0.shape}"
            )
        if not np.allclose(P0, P0.T) or np.any(np.linalg.eigvalsh(0.5 * (P0 + P0.T)) <= 0.0):
            raise TrackingArgumentError("TargetEKF: P0 must be symmetric positive definite")
        self.dt_s = float(dt_s)
        self._kf = ExtendedKalmanFilter(dim_x=STATE_DIM, dim_z=1)
        self._kf.F, self._kf.Q = constant_velocity_model(dt_s, q)
        # filterpy keeps x as given; a flat (4,) vector keeps every product flat.
        self._kf.x = x0.copy()
        self._kf.P = 0.5 * (P0 + P0.T)

    @property
    def x(self) -> np.ndarray:
        """(4,) current state estimate (a copy)."""
        return np.array(self._kf.x, dtype=float).reshape(STATE_DIM)

    @property
    def P(self) -> np.ndarray:
        """(4, 4) current covariance (a copy)."""
        return np.array(self._kf.P, dtype=float)

    @property
    def position(self) -> np.ndarray:
        """(2,) current position estimate in metres."""
        return self.x[:2]

    @property
    def position_cov(self) -> np.ndarray:
        """(2, 2) position block ``P_pp`` of the covariance, m²."""
        return self.P[:2, :2]

    def predict(self) -> None:
        """Propagate one step: ``x̂(k+1|k) = Φ x̂(k|k)``, ``P(k+1|k) = Φ P Φᵀ + Q_d`` (Z 3)."""
        self._kf.predict()

    def update(self, observations: Sequence[Observation]) -> None:
        """Process all observations of one time step as one stacked measurement (Z 19).

        An empty sequence leaves the estimate unchanged (nobody saw the target).
        """
        observations = list(observations)
        for i, obs in enumerate(observations):
            if not isinstance(obs, Observation):
                raise TrackingArgumentError(
                    f"TargetEKF.update: observations[{i}] must be an Observation, "
                    f"got {type(obs).__name__}"
                )
        if not observations:
            return
        z = np.concatenate([obs.z for obs in observations])
        is_bearing = np.concatenate(
            [
                [False] * int(obs.sensor.has_distance) + [True] * int(obs.sensor.has_bearing)
                for obs in observations
            ]
        )
        blocks = [measurement_noise(obs.sensor) for obs in observations]
        R = np.zeros((z.size, z.size))
        start = 0
        for block in blocks:
            n = block.shape[0]
            R[start : start + n, start : start + n] = block
            start += n

        def hx(x):
            return np.concatenate([measure(o.sensor, o.sensor_pose, x) for o in observations])

        def jac(x):
            return np.vstack(
                [measurement_jacobian(o.sensor, o.sensor_pose, x) for o in observations]
            )

        def residual(a, b):
            y = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
            y[is_bearing] = wrap_angle(y[is_bearing])
            return y

        self._kf.update(z, jac, hx, R=R, residual=residual)
        self._kf.P = 0.5 * (self._kf.P + self._kf.P.T)
