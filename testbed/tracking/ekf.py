"""Extended Kalman filter on the target state (Z §III-A, §III-C).

Built on :class:`filterpy.kalman.ExtendedKalmanFilter` for the prediction; this module adds what
the tracking problem needs on top: a constant-velocity model, and one update with a
*heterogeneous* set of observations (distance, bearing or both from each sensor) with a bearing
innovation wrapped to (−π, π] so that a target seen across the ±π cut does not produce a 2π
residual.

The update is the stacked EKF update of (Z 19), every measurement linearised at the prediction,
computed in information form (:func:`information_update`): the measurements are independent and
only see the position, so the whole stack enters as one 2×2 information matrix and one
2-vector, sums of one small term per sensor. M sensors cost M small terms and one 2×2 solve
instead of the 2M × 2M innovation covariance a textbook update inverts; the posterior is the
same (tests/tracking/test_tracking_landed_reference.py holds them equal to 1e-9).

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
from .models import STATE_DIM, SensorModel, constant_velocity_model, wrap_angle

__all__ = ["Observation", "TargetEKF", "information_update"]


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
        m = len(observations)
        poses = np.array([obs.sensor_pose for obs in observations])
        z_d = np.zeros(m)
        z_b = np.zeros(m)
        w_d = np.zeros(m)
        w_b = np.zeros(m)
        for i, obs in enumerate(observations):
            sensor, z = obs.sensor, obs.z
            if sensor.sigma_d_m is not None:
                z_d[i] = z[0]
                w_d[i] = 1.0 / sensor.sigma_d_m**2
            if sensor.sigma_theta_rad is not None:
                z_b[i] = z[-1]
                w_b[i] = 1.0 / sensor.sigma_theta_rad**2
        self._kf.x, self._kf.P = information_update(
            self._kf.x, self._kf.P, poses[:, :2], poses[:, 2], z_d, z_b, w_d, w_b
        )


def information_update(x, P, sensor_xy, heading_rad, z_d, z_b, w_d, w_b):
    """One EKF update with M independent distance/bearing measurements, in information form.

    Every measurement is linearised at ``x`` (the stacked update of Z 19). With ``E = [I₂ 0]``,
    ``H_i = h_i E`` and the information the stack adds about the position
    ``Y = Σ_i h_iᵀ R_i⁻¹ h_i`` (2×2) and its innovation ``g = Σ_i h_iᵀ R_i⁻¹ y_i`` (2,),
    the batch posterior ``(P⁻¹ + EᵀYE)⁻¹`` is, by the matrix inversion lemma,

        P⁺ Eᵀ = P Eᵀ (I + Y P_pp)⁻¹,   x⁺ = x + P⁺ Eᵀ g,   P⁺ = P − P⁺ Eᵀ Y E P,

    one 2×2 solve whatever M (``Y`` may be singular, e.g. one bearing: nothing is inverted but
    ``I + Y P_pp``, whose determinant is ``det(P_pp⁻¹ + Y)·det(P_pp) > 0``).

    Args:
        x: (4,) predicted state. P: (4, 4) its covariance.
        sensor_xy: (M, 2) sensor positions, m. heading_rad: (M,) sensor headings.
        z_d: (M,) measured distances, m (any value where ``w_d`` is 0).
        z_b: (M,) measured bearings, rad (any value where ``w_b`` is 0).
        w_d: (M,) ``1/σ_d²`` (1/m²), 0 for a sensor without a distance.
        w_b: (M,) ``1/σ_θ²`` (1/rad²), 0 for a sensor without a bearing.

    Returns:
        ``(x⁺, P⁺)``, the posterior state (4,) and covariance (4, 4) (symmetrised).
    """
    x = np.asarray(x, dtype=float).reshape(STATE_DIM)
    P = np.asarray(P, dtype=float)
    rel = x[:2] - np.asarray(sensor_xy, dtype=float)  # p = p_T − p_S
    rx, ry = rel[:, 0], rel[:, 1]
    rr = rx * rx + ry * ry
    if np.any(rr == 0.0):
        at = np.asarray(sensor_xy)[np.flatnonzero(rr == 0.0)[0]].tolist()
        raise TrackingArgumentError(
            f"information_update: the sensor at {at} sits on the target; "
            "distance and bearing are undefined there"
        )
    d = np.sqrt(rr)
    # Residuals; a measurement a sensor lacks has weight 0, and its residual is set to 0 so
    # that whatever stands in z for it cannot reach the sums.
    y_d = np.where(w_d > 0.0, z_d - d, 0.0)
    predicted_b = wrap_angle(np.arctan2(ry, rx) - heading_rad)
    y_b = np.where(w_b > 0.0, wrap_angle(z_b - predicted_b), 0.0)
    # h_d = pᵀ/‖p‖, h_θ = (Jp)ᵀ/(pᵀp): h_d h_dᵀ = ppᵀ/rr and h_θ h_θᵀ = JppᵀJᵀ/rr².
    wd_rr = w_d / rr
    wb_rr2 = w_b / (rr * rr)
    y00 = wd_rr @ (rx * rx) + wb_rr2 @ (ry * ry)
    y01 = (wd_rr - wb_rr2) @ (rx * ry)
    y11 = wd_rr @ (ry * ry) + wb_rr2 @ (rx * rx)
    Y = np.array([[y00, y01], [y01, y11]])
    gd = w_d * y_d / d
    gb = w_b * y_b / rr
    g = np.array([gd @ rx - gb @ ry, gd @ ry + gb @ rx])
    PE = P[:, :2]
    # (I + Y P_pp)⁻¹ written out: a 2×2 inverse through LAPACK costs more than the sums above.
    (m00, m01), (m10, m11) = np.eye(2) + Y @ P[:2, :2]
    det = m00 * m11 - m01 * m10
    K = PE @ (np.array([[m11, -m01], [-m10, m00]]) / det)  # = P⁺ Eᵀ
    x_new = x + K @ g
    P_new = P - K @ (Y @ PE.T)
    return x_new, 0.5 * (P_new + P_new.T)
