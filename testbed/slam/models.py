"""Robot process model (S 18) and range–bearing beacon observations (S 20).

Robot state ``[x_m, y_m, φ_rad]`` in the world frame; control ``u = [v, γ]`` (speed m/s, turn
rate rad/s) held over one step of ``T`` seconds, with actuator noise ``[δv, δγ]`` (S 18)::

    x' = x + (v + δv) T cos(φ + (γ + δγ) T)
    y' = y + (v + δv) T sin(φ + (γ + δγ) T)
    φ' = φ + (γ + δγ) T

The robot turns first and then drives (rotate, then translate), as in the paper. Beacons are
stationary points ``[x_m, y_m]``. The sensor measures every beacon's range and bearing (S 20),
the bearing relative to the robot's heading and wrapped to (−π, π]; range noise is much larger
than bearing noise in the paper's set-up ("near bearing-only"), but nothing here assumes it.

All angles go through one helper, :func:`wrap_angle` (the project's, re-exported here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from testbed.mocap.frames import wrap_angle

from ._checks import nonnegative, points, positive, vector
from .errors import SlamArgumentError

__all__ = ["MotionModel", "RangeBearingSensor", "wrap_angle", "POSE_DIM", "BEACON_DIM"]

POSE_DIM = 3
BEACON_DIM = 2


@dataclass(frozen=True)
class MotionModel:
    """Rotate-then-translate unicycle step with actuator noise (S 18).

    Attributes:
        dt_s: step length ``T``, s, > 0.
        sigma_speed_mps: standard deviation of the speed noise ``δv``, m/s, >= 0.
        sigma_turn_rate_radps: standard deviation of the turn-rate noise ``δγ``, rad/s, >= 0.
            The noise is white from step to step and constant within a step.
    """

    dt_s: float
    sigma_speed_mps: float
    sigma_turn_rate_radps: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt_s", positive("MotionModel", "dt_s", self.dt_s))
        for name in ("sigma_speed_mps", "sigma_turn_rate_radps"):
            object.__setattr__(self, name, nonnegative("MotionModel", name, getattr(self, name)))

    @property
    def noise_cov(self) -> np.ndarray:
        """(2, 2) covariance ``Σ`` of ``[δv, δγ]``, (m/s)² and (rad/s)²."""
        return np.diag([self.sigma_speed_mps**2, self.sigma_turn_rate_radps**2])

    def step(self, pose, speed_mps: float, turn_rate_radps: float, noise=(0.0, 0.0)) -> np.ndarray:
        """Pose after one step, (3,); ``noise`` is ``[δv, δγ]`` (zero for the prediction)."""
        pose = vector("MotionModel.step", "pose", pose, POSE_DIM)
        dv, dg = vector("MotionModel.step", "noise", noise, 2)
        v = float(speed_mps) + dv
        heading = pose[2] + (float(turn_rate_radps) + dg) * self.dt_s
        return np.array(
            [
                pose[0] + v * self.dt_s * math.cos(heading),
                pose[1] + v * self.dt_s * math.sin(heading),
                wrap_angle(heading),
            ]
        )

    def jacobians(self, pose, speed_mps: float, turn_rate_radps: float) -> tuple[np.ndarray, np.ndarray]:
        """``(F, G)``: Jacobians of (S 18) at zero noise w.r.t. the pose (3, 3) and ``[δv, δγ]`` (3, 2)."""
        pose = vector("MotionModel.jacobians", "pose", pose, POSE_DIM)
        F, G = motion_jacobians(pose[2], float(speed_mps), np.array([float(turn_rate_radps)]), self.dt_s)
        return F[0], G[0]


def motion_jacobians(heading_rad: float, speed_mps: float, turn_rates_radps: np.ndarray, dt_s: float):
    """Batched (S 18) Jacobians for several turn rates (the planner's children of one node).

    Returns ``F`` (K, 3, 3) and ``G`` (K, 3, 2); private to the library (no checks).
    """
    k = turn_rates_radps.shape[0]
    heading = heading_rad + turn_rates_radps * dt_s
    c, s = np.cos(heading), np.sin(heading)
    vt = speed_mps * dt_s
    F = np.zeros((k, 3, 3))
    F[:, 0, 0] = F[:, 1, 1] = F[:, 2, 2] = 1.0
    F[:, 0, 2] = -vt * s
    F[:, 1, 2] = vt * c
    G = np.zeros((k, 3, 2))
    G[:, 0, 0] = dt_s * c
    G[:, 1, 0] = dt_s * s
    G[:, 0, 1] = -vt * dt_s * s
    G[:, 1, 1] = vt * dt_s * c
    G[:, 2, 1] = dt_s
    return F, G


@dataclass(frozen=True)
class RangeBearingSensor:
    """Range and bearing to point beacons (S 20), with an optional range limit and field of view.

    Attributes:
        sigma_range_m: standard deviation of the range noise ``δr``, m, > 0.
        sigma_bearing_rad: standard deviation of the bearing noise ``δθ``, rad, > 0.
        max_range_m: beacons farther than this are not observed (default ``inf``: all are,
            as in the paper).
        fov_rad: full width of the field of view, centred on the heading, in (0, 2π]
            (default 2π: all around).
        min_range_m: beacons closer than this are not observed (default 0). The bearing
            Jacobian grows as ``1/r``, so a robot passing right by a beacon can break the
            filter's linearisation; a small minimum range is a guard the paper does not need.
    """

    sigma_range_m: float
    sigma_bearing_rad: float
    max_range_m: float = math.inf
    fov_rad: float = 2.0 * math.pi
    min_range_m: float = 0.0

    def __post_init__(self) -> None:
        owner = "RangeBearingSensor"
        for name in ("sigma_range_m", "sigma_bearing_rad"):
            object.__setattr__(self, name, positive(owner, name, getattr(self, name)))
        object.__setattr__(self, "max_range_m", positive(owner, "max_range_m", self.max_range_m, True))
        object.__setattr__(self, "min_range_m", nonnegative(owner, "min_range_m", self.min_range_m))
        fov = positive(owner, "fov_rad", self.fov_rad)
        if fov > 2.0 * math.pi + 1e-12:
            raise SlamArgumentError(f"{owner}: fov_rad must be in (0, 2π], got {fov!r}")
        object.__setattr__(self, "fov_rad", min(fov, 2.0 * math.pi))
        if self.min_range_m >= self.max_range_m:
            raise SlamArgumentError(
                f"{owner}: min_range_m={self.min_range_m} must be below max_range_m={self.max_range_m}"
            )

    @property
    def noise_cov(self) -> np.ndarray:
        """(2, 2) covariance ``R`` of one beacon's ``[δr, δθ]``, m² and rad²."""
        return np.diag([self.sigma_range_m**2, self.sigma_bearing_rad**2])

    @property
    def all_around(self) -> bool:
        """True when every beacon is observed at every pose (no range limit, no blind sector)."""
        return (
            self.max_range_m == math.inf and self.min_range_m == 0.0 and self.fov_rad >= 2.0 * math.pi
        )

    def measure(self, pose, beacons_xy) -> np.ndarray:
        """(M, 2) noise-free ``[r_m, θ_rad]`` of each beacon seen from ``pose`` (S 20)."""
        pose = vector("RangeBearingSensor.measure", "pose", pose, POSE_DIM)
        b = points("RangeBearingSensor.measure", "beacons_xy", beacons_xy)
        d = b - pose[:2]
        r = np.hypot(d[:, 0], d[:, 1])
        theta = wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - pose[2])
        return np.column_stack([r, np.atleast_1d(theta)])

    def visible(self, pose, beacons_xy) -> np.ndarray:
        """(M,) booleans: which beacons the sensor observes from ``pose``."""
        z = self.measure(pose, beacons_xy)
        ok = (z[:, 0] <= self.max_range_m) & (z[:, 0] >= self.min_range_m) & (z[:, 0] > 0.0)
        if self.fov_rad < 2.0 * math.pi:
            ok &= np.abs(z[:, 1]) <= 0.5 * self.fov_rad
        return ok

    def jacobians(self, pose, beacons_xy) -> tuple[np.ndarray, np.ndarray]:
        """``(H_pose, H_beacon)``: (M, 2, 3) and (M, 2, 2) Jacobians of (S 20) per beacon.

        With ``d = b − p``, ``q = dᵀd``, ``r = √q``, columns ``[x, y, φ | b_x, b_y]``: range row
        ``[−d_x/r, −d_y/r, 0 | d_x/r, d_y/r]``, bearing row ``[d_y/q, −d_x/q, −1 | −d_y/q, d_x/q]``.
        """
        pose = vector("RangeBearingSensor.jacobians", "pose", pose, POSE_DIM)
        b = points("RangeBearingSensor.jacobians", "beacons_xy", beacons_xy)
        d = b - pose[:2]
        q = np.einsum("mi,mi->m", d, d)
        if np.any(q == 0.0):
            raise SlamArgumentError("RangeBearingSensor.jacobians: a beacon sits on the robot (r = 0)")
        r = np.sqrt(q)
        m = b.shape[0]
        hb = np.empty((m, 2, 2))
        hb[:, 0, 0] = d[:, 0] / r
        hb[:, 0, 1] = d[:, 1] / r
        hb[:, 1, 0] = -d[:, 1] / q
        hb[:, 1, 1] = d[:, 0] / q
        hp = np.zeros((m, 2, 3))
        hp[:, :, :2] = -hb
        hp[:, 1, 2] = -1.0
        return hp, hb

    def inverse(self, pose, z) -> np.ndarray:
        """(2,) beacon position from one observation ``z = [r_m, θ_rad]`` (inverse of (S 20))."""
        pose = vector("RangeBearingSensor.inverse", "pose", pose, POSE_DIM)
        r, theta = vector("RangeBearingSensor.inverse", "z", z, 2)
        a = pose[2] + theta
        return np.array([pose[0] + r * math.cos(a), pose[1] + r * math.sin(a)])

    def inverse_jacobians(self, pose, z) -> tuple[np.ndarray, np.ndarray]:
        """``(G_pose, G_z)``: Jacobians of :meth:`inverse` w.r.t. the pose (2, 3) and ``z`` (2, 2)."""
        pose = vector("RangeBearingSensor.inverse_jacobians", "pose", pose, POSE_DIM)
        r, theta = vector("RangeBearingSensor.inverse_jacobians", "z", z, 2)
        a = pose[2] + theta
        c, s = math.cos(a), math.sin(a)
        g_pose = np.array([[1.0, 0.0, -r * s], [0.0, 1.0, r * c]])
        g_z = np.array([[c, -r * s], [s, r * c]])
        return g_pose, g_z

    def simulate(self, pose, beacons_xy, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Noisy observations from the *true* ``pose`` of the *true* beacons.

        Returns ``(z, seen)``: (M, 2) measurements ``[r_m, θ_rad]`` (bearing wrapped) and (M,)
        booleans; rows with ``seen`` False are not observations and hold NaN. Draws exactly
        ``2 M`` normals whatever is visible, so random streams stay aligned between planners.
        """
        if not isinstance(rng, np.random.Generator):
            raise SlamArgumentError(
                f"RangeBearingSensor.simulate: rng must be a numpy.random.Generator, got {type(rng).__name__}"
            )
        z = self.measure(pose, beacons_xy)
        noise = rng.standard_normal(z.shape) * np.array([self.sigma_range_m, self.sigma_bearing_rad])
        z = z + noise
        z[:, 1] = wrap_angle(z[:, 1])
        seen = self.visible(pose, beacons_xy)
        z[~seen] = np.nan
        return z, seen
