"""Target motion model and relative measurement models (Z §III-A, §III-B).

Target state ``x_T = [x, y, ẋ, ẏ]`` (m, m, m/s, m/s) in the global frame. A sensor with known
pose ``(x_S, y_S, φ_S)`` measures, with ``p = p_T − p_S``:

- distance ``d = ‖p‖ + n_d``, ``n_d ~ N(0, σ_d²)``;
- bearing ``θ = atan2(p_y, p_x) − φ_S + n_θ``, ``n_θ ~ N(0, σ_θ²)``;
- or both (in that order: ``[d, θ]``).

A team is heterogeneous: each sensor carries a :class:`SensorModel`. Jacobians with respect to
the target *position* (Z 11), ``h_d = pᵀ/‖p‖`` and ``h_θ = (J p)ᵀ/(pᵀp)`` with
``J = [[0, −1], [1, 0]]``, are padded with zeros for the velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import finite_positive, vector
from .errors import TrackingArgumentError

__all__ = [
    "J_ROT",
    "SensorModel",
    "constant_velocity_model",
    "wrap_angle",
    "measure",
    "measurement_jacobian",
    "measurement_noise",
    "simulate_measurement",
]

#: Rotation by +π/2, ``J = C(−π/2)ᵀ`` in the paper's notation: ``J p`` is ``p`` turned left.
J_ROT = np.array([[0.0, -1.0], [1.0, 0.0]])

STATE_DIM = 4


@dataclass(frozen=True)
class SensorModel:
    """What one tracking sensor measures and how noisy it is.

    Attributes:
        sigma_d_m: standard deviation of the distance noise in metres, or ``None`` when the
            sensor has no distance measurement (``κ_d = 0``).
        sigma_theta_rad: standard deviation of the bearing noise in radians, or ``None`` when the
            sensor has no bearing measurement (``κ_θ = 0``).

    Use the constructors :meth:`distance_bearing`, :meth:`bearing_only`, :meth:`distance_only`.
    """

    sigma_d_m: float | None = None
    sigma_theta_rad: float | None = None

    def __post_init__(self) -> None:
        if self.sigma_d_m is None and self.sigma_theta_rad is None:
            raise TrackingArgumentError(
                "SensorModel: a sensor must measure distance, bearing or both; "
                "got sigma_d_m=None and sigma_theta_rad=None"
            )
        if self.sigma_d_m is not None:
            object.__setattr__(
                self, "sigma_d_m", finite_positive("SensorModel", "sigma_d_m", self.sigma_d_m)
            )
        if self.sigma_theta_rad is not None:
            object.__setattr__(
                self,
                "sigma_theta_rad",
                finite_positive("SensorModel", "sigma_theta_rad", self.sigma_theta_rad),
            )

    @classmethod
    def distance_bearing(cls, sigma_d_m: float, sigma_theta_rad: float) -> SensorModel:
        return cls(sigma_d_m=sigma_d_m, sigma_theta_rad=sigma_theta_rad)

    @classmethod
    def bearing_only(cls, sigma_theta_rad: float) -> SensorModel:
        return cls(sigma_theta_rad=sigma_theta_rad)

    @classmethod
    def distance_only(cls, sigma_d_m: float) -> SensorModel:
        return cls(sigma_d_m=sigma_d_m)

    @property
    def has_distance(self) -> bool:
        return self.sigma_d_m is not None

    @property
    def has_bearing(self) -> bool:
        return self.sigma_theta_rad is not None

    @property
    def dim(self) -> int:
        """Number of scalar measurements per observation (1 or 2)."""
        return int(self.has_distance) + int(self.has_bearing)

    @property
    def info_weights(self) -> tuple[float, float]:
        """``(κ_d/σ_d², κ_θ/σ_θ²)``: the weights of the two information terms in (Z 22).

        Units 1/m² and 1/rad². A measurement the sensor lacks has weight 0.
        """
        a = 0.0 if self.sigma_d_m is None else 1.0 / self.sigma_d_m**2
        b = 0.0 if self.sigma_theta_rad is None else 1.0 / self.sigma_theta_rad**2
        return a, b


def constant_velocity_model(dt_s: float, q: float) -> tuple[np.ndarray, np.ndarray]:
    """Discretised zero-acceleration model (Z 66): ``x(k+1) = Φ x(k) + w_d``.

    Args:
        dt_s: time step δt in seconds, > 0.
        q: continuous white-acceleration noise intensity in m²/s³ (``E[w wᵀ] = q I₂ δ(t−t')``), > 0.

    Returns:
        ``(Φ, Q_d)``, both (4, 4): ``Φ = [[I, δt I], [0, I]]``,
        ``Q_d = q [[δt³/3 I, δt²/2 I], [δt²/2 I, δt I]]``.
    """
    dt = finite_positive("constant_velocity_model", "dt_s", dt_s)
    q = finite_positive("constant_velocity_model", "q", q)
    eye = np.eye(2)
    phi = np.block([[eye, dt * eye], [np.zeros((2, 2)), eye]])
    qd = q * np.block([[dt**3 / 3.0 * eye, dt**2 / 2.0 * eye], [dt**2 / 2.0 * eye, dt * eye]])
    return phi, qd


def wrap_angle(angle):
    """Wrap radians to (−π, π]; works on scalars and arrays."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    # np.mod maps +π to −π; the project's convention keeps +π.
    wrapped = np.where(wrapped == -math.pi, math.pi, wrapped)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def _relative(owner: str, sensor_pose, target_pos) -> tuple[np.ndarray, float]:
    pose = vector(owner, "sensor_pose", sensor_pose, 3)
    target = np.asarray(target_pos, dtype=float)[:2]
    if target.shape != (2,) or not np.all(np.isfinite(target)):
        raise TrackingArgumentError(
            f"{owner}: target_pos must hold a finite position (x, y), got {target_pos!r}"
        )
    rel = target - pose[:2]
    if float(rel @ rel) == 0.0:
        raise TrackingArgumentError(
            f"{owner}: the sensor at {pose[:2].tolist()} sits on the target; "
            "distance and bearing are undefined there"
        )
    return rel, float(pose[2])


def measure(sensor: SensorModel, sensor_pose, target_pos) -> np.ndarray:
    """Noise-free measurement ``h(x)`` of one sensor.

    Args:
        sensor: the sensor's model.
        sensor_pose: (3,) ``[x_m, y_m, heading_rad]`` of the sensor, global frame.
        target_pos: target position (2,) in metres (a longer state vector is accepted; its first
            two entries are used).

    Returns:
        ``[d, θ]``, ``[θ]`` or ``[d]`` (shape ``(sensor.dim,)``; m and rad, θ wrapped).
    """
    rel, heading = _relative("measure", sensor_pose, target_pos)
    out = []
    if sensor.has_distance:
        out.append(math.hypot(rel[0], rel[1]))
    if sensor.has_bearing:
        out.append(wrap_angle(math.atan2(rel[1], rel[0]) - heading))
    return np.array(out)


def measurement_jacobian(sensor: SensorModel, sensor_pose, target_state) -> np.ndarray:
    """Jacobian of :func:`measure` w.r.t. the full target state, shape ``(sensor.dim, 4)``.

    Only the position columns are non-zero (Z 9), (Z 13), (Z 16).
    """
    rel, _ = _relative("measurement_jacobian", sensor_pose, target_state)
    rr = float(rel @ rel)
    rows = []
    if sensor.has_distance:
        rows.append(np.r_[rel / math.sqrt(rr), 0.0, 0.0])
    if sensor.has_bearing:
        rows.append(np.r_[(J_ROT @ rel) / rr, 0.0, 0.0])
    return np.array(rows)


def measurement_noise(sensor: SensorModel) -> np.ndarray:
    """Noise covariance ``R`` of one observation, ``(sensor.dim, sensor.dim)``, diagonal."""
    diag = []
    if sensor.has_distance:
        diag.append(sensor.sigma_d_m**2)
    if sensor.has_bearing:
        diag.append(sensor.sigma_theta_rad**2)
    return np.diag(diag)


def simulate_measurement(
    sensor: SensorModel, sensor_pose, target_pos, rng: np.random.Generator
) -> np.ndarray:
    """A noisy measurement from the true target position (bearing wrapped)."""
    if not isinstance(rng, np.random.Generator):
        raise TrackingArgumentError(
            f"simulate_measurement: rng must be a numpy.random.Generator, got {type(rng).__name__}"
        )
    z = measure(sensor, sensor_pose, target_pos)
    z = z + rng.standard_normal(z.shape) * np.sqrt(np.diag(measurement_noise(sensor)))
    if sensor.has_bearing:
        z[-1] = wrap_angle(z[-1])
    return z
