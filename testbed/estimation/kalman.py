"""The thesis Kalman filter (SPEC §5; thesis §5.3 and its DSP code).

State x = [x_m, y_m, θ_rad] in the arena frame (θ unwrapped: it accumulates turns, as the
thesis's ``theta_kal`` does). Prediction with u = [v_mps, ω_radps] and step Δt (s)::

    x ← x + B u,   B = [[cos θ·Δt, 0], [sin θ·Δt, 0], [0, Δt]]      (F = I)
    P ← P + Q_step

Update with a mocap pose z = [x, y, θ] (H = I; θ already unwrapped against the estimate)::

    K = P (P + R)⁻¹,   x ← x + K (z − x),   P ← (I − K) P

(written in Joseph form, (I−K)P(I−K)ᵀ + KRKᵀ, equal for the optimal K and numerically safer,
as filterpy's ``KalmanFilter`` does.)

These few lines are written out rather than run on filterpy's ``KalmanFilter``: importing
filterpy imports scipy.stats, about 1.2 s of start-up in every agent process (and N agents
start at once on a small machine), for a 3-state linear filter. The tests hold this filter
equal, step by step, to filterpy's.

Q is per prediction step at the thesis rate: the DSP adds Q once per 1 ms tick. So that the
filter behaves the same at another odometry rate, ``Q_step = Q · Δt / q_reference_dt_s`` with
``q_reference_dt_s = 0.001``: at 1 kHz that is exactly the thesis's ``P ← P + Q``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

_SHAPE = np.array([[1.0, 0.0, 0.1], [0.0, 1.0, 0.1], [0.1, 0.1, 1.0]])
THESIS_Q = 1e-4 * _SHAPE  # ProcUncert 0.0001, CovScalar 10
THESIS_R = 1.0 * _SHAPE  # MeasUncert 1


def _matrix3(name: str, value: object) -> np.ndarray:
    m = np.array(value, dtype=float)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise ValueError(f"KalmanConfig: {name} must be a finite 3x3 matrix, got shape {m.shape}")
    if not np.allclose(m, m.T):
        raise ValueError(f"KalmanConfig: {name} must be symmetric, got {m.tolist()}")
    if np.linalg.eigvalsh(m).min() < 0.0:
        raise ValueError(f"KalmanConfig: {name} must be positive semi-definite, got {m.tolist()}")
    return m


@dataclass(frozen=True)
class KalmanConfig:
    """Filter parameters (thesis values by default).

    q: process noise added per ``q_reference_dt_s`` of prediction, 3×3 ([m², m², rad²]).
    r: mocap measurement noise, 3×3.
    p0: initial covariance (thesis: identity).
    q_reference_dt_s: the step Q is stated for (s); the thesis's 1 kHz tick.
    """

    q: tuple = tuple(map(tuple, THESIS_Q))
    r: tuple = tuple(map(tuple, THESIS_R))
    p0: tuple = tuple(map(tuple, np.eye(3)))
    q_reference_dt_s: float = 0.001

    def __post_init__(self) -> None:
        for name in ("q", "r", "p0"):
            _matrix3(name, getattr(self, name))
        if not (self.q_reference_dt_s > 0.0 and math.isfinite(self.q_reference_dt_s)):
            raise ValueError(f"KalmanConfig: q_reference_dt_s must be positive, got {self.q_reference_dt_s!r}")


@dataclass
class ThesisKalman:
    """The thesis filter: ``state`` (3,) and ``covariance`` (3, 3), both returned as copies."""

    config: KalmanConfig = field(default_factory=KalmanConfig)

    def __post_init__(self) -> None:
        self._q = np.array(self.config.q, dtype=float)
        self._r = np.array(self.config.r, dtype=float)
        self._P = np.array(self.config.p0, dtype=float)
        self._x = np.zeros(3)
        self._K = np.zeros((3, 3))

    @property
    def state(self) -> np.ndarray:
        """(3,) [x_m, y_m, θ_rad] (a copy)."""
        return self._x.copy()

    @property
    def covariance(self) -> np.ndarray:
        """(3, 3) P (a copy)."""
        return self._P.copy()

    @property
    def gain(self) -> np.ndarray:
        """(3, 3) the last update's K."""
        return self._K.copy()

    def reset(self, pose: np.ndarray, covariance: np.ndarray | None = None) -> None:
        """Set the state to ``pose`` (3,); the covariance to ``covariance`` (default: keep P)."""
        p = np.asarray(pose, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise ValueError(f"ThesisKalman.reset: pose must be finite, got {p.tolist()}")
        self._x = p.copy()
        if covariance is not None:
            self._P = _matrix3("covariance", covariance)

    def control_matrix(self, dt_s: float) -> np.ndarray:
        """(3, 2) B at the current heading."""
        th = self._x[2]
        return np.array([[math.cos(th) * dt_s, 0.0], [math.sin(th) * dt_s, 0.0], [0.0, dt_s]])

    def predict(self, v_mps: float, omega_radps: float, dt_s: float) -> None:
        """Dead-reckoning step over ``dt_s`` (s) with speed ``v_mps`` and turn rate ``omega_radps``."""
        if not (dt_s > 0.0 and math.isfinite(dt_s)):
            raise ValueError(f"ThesisKalman.predict: dt_s must be positive, got {dt_s!r}")
        th = self._x[2]
        self._x = self._x + np.array([math.cos(th) * v_mps * dt_s, math.sin(th) * v_mps * dt_s, omega_radps * dt_s])
        self._P = self._P + self._q * (dt_s / self.config.q_reference_dt_s)

    def update(self, z: np.ndarray) -> None:
        """Mocap update with z (3,) [x_m, y_m, θ_rad], θ already unwrapped against the state."""
        zz = np.asarray(z, dtype=float).reshape(3)
        if not np.all(np.isfinite(zz)):
            raise ValueError(f"ThesisKalman.update: z must be finite, got {zz.tolist()}")
        P, R = self._P, self._r
        K = np.linalg.solve((P + R).T, P.T).T  # P (P + R)^-1, both symmetric
        I_K = np.eye(3) - K
        self._x = self._x + K @ (zz - self._x)
        self._P = I_K @ P @ I_K.T + K @ R @ K.T
        self._K = K
