"""EKF-SLAM over the robot pose and all beacons (S 5)–(S 9), with beacon initialisation.

State ``x = [x_r, y_r, φ_r, x_1, y_1, …, x_m, y_m]`` (m, m, rad, then metres), beacons in the
order they were first seen; their identities (data association is known: every observation
names its beacon) are kept in :attr:`SlamEstimate.beacon_ids`.

- **Predict** (S 5)–(S 6): only the robot moves; ``P ← F P Fᵀ + G Σ Gᵀ`` with ``F``, ``G`` the
  Jacobians of (S 18) w.r.t. the pose and the actuator noise, acting on the robot rows only.
- **Update** (S 7)–(S 9): all observations of already-mapped beacons of one step are stacked
  into one measurement; the bearing innovation is wrapped to (−π, π]. The covariance update uses
  the **Joseph form** ``(I − K H) P (I − K H)ᵀ + K R Kᵀ``, which stays positive semi-definite
  whatever the rounding, followed by symmetrisation ``(P + Pᵀ)/2``; so the joint covariance
  stays symmetric and positive definite (the tests check both).
- **Initialisation** from the first observation of a beacon: the inverse observation model
  ``b = p + r [cos(φ + θ), sin(φ + θ)]`` with Jacobians ``G_p`` (w.r.t. the pose) and ``G_z``
  (w.r.t. ``[r, θ]``) gives ``P_bb = G_p P_rr G_pᵀ + G_z R G_zᵀ`` and ``P_bx = G_p P_r·`` (the
  new beacon is correlated with everything the pose is correlated with). A first observation
  initialises its beacon and is not used again as an update. Known beacons update first, then
  new ones are initialised from the updated pose.

Functions are pure (an estimate in, a new estimate out); :class:`SlamEKF` is a thin holder for
an agent that runs ``predict`` on odometry and ``update`` on each beacon datagram.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ._checks import number, spd, vector
from .errors import SlamArgumentError
from .models import BEACON_DIM, POSE_DIM, MotionModel, RangeBearingSensor, wrap_angle

__all__ = [
    "BeaconObservation",
    "SlamEstimate",
    "SlamEKF",
    "predict",
    "update",
    "add_beacon",
    "observations_from_array",
]


@dataclass(frozen=True)
class BeaconObservation:
    """One range–bearing observation of one identified beacon.

    Attributes:
        beacon_id: the beacon's identity (any int; known data association).
        range_m: measured range, m.
        bearing_rad: measured bearing relative to the robot's heading, rad (wrapped here).
    """

    beacon_id: int
    range_m: float
    bearing_rad: float

    def __post_init__(self) -> None:
        if isinstance(self.beacon_id, bool) or not isinstance(self.beacon_id, (int, np.integer)):
            raise SlamArgumentError(f"BeaconObservation: beacon_id must be an int, got {self.beacon_id!r}")
        object.__setattr__(self, "beacon_id", int(self.beacon_id))
        object.__setattr__(self, "range_m", number("BeaconObservation", "range_m", self.range_m))
        object.__setattr__(
            self, "bearing_rad", wrap_angle(number("BeaconObservation", "bearing_rad", self.bearing_rad))
        )

    @property
    def z(self) -> np.ndarray:
        """(2,) ``[range_m, bearing_rad]``."""
        return np.array([self.range_m, self.bearing_rad])


@dataclass(frozen=True)
class SlamEstimate:
    """Mean and joint covariance of robot and beacons at one time step.

    Attributes:
        mean: (3 + 2m,) ``[x_m, y_m, φ_rad, x_1, y_1, …]``.
        cov: (3 + 2m, 3 + 2m) joint covariance, symmetric positive definite.
        beacon_ids: the m beacon identities, in state order.
    """

    mean: np.ndarray
    cov: np.ndarray = field(repr=False)
    beacon_ids: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        ids = tuple(int(i) for i in self.beacon_ids)
        if len(set(ids)) != len(ids):
            raise SlamArgumentError(f"SlamEstimate: beacon_ids must be distinct, got {ids}")
        n = POSE_DIM + BEACON_DIM * len(ids)
        # Copies: the estimate owns its arrays and marks them read-only.
        mean = np.array(self.mean, dtype=float)
        cov = np.array(self.cov, dtype=float)
        if mean.shape != (n,) or cov.shape != (n, n):
            raise SlamArgumentError(
                f"SlamEstimate: with {len(ids)} beacons mean must have shape ({n},) and cov ({n}, {n}), "
                f"got {mean.shape} and {cov.shape}"
            )
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
            raise SlamArgumentError("SlamEstimate: mean and cov must be finite")
        mean.setflags(write=False)
        cov.setflags(write=False)
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "cov", cov)
        object.__setattr__(self, "beacon_ids", ids)

    @classmethod
    def initial(cls, pose, pose_cov) -> "SlamEstimate":
        """An estimate with no beacons yet: robot pose (3,) and its covariance (3, 3), SPD."""
        return cls(
            vector("SlamEstimate.initial", "pose", pose, POSE_DIM),
            spd("SlamEstimate.initial", "pose_cov", pose_cov, POSE_DIM),
            (),
        )

    @property
    def n_states(self) -> int:
        """Number of states ``M = 3 + 2m`` (the paper's normaliser in Table I)."""
        return self.mean.shape[0]

    @property
    def n_beacons(self) -> int:
        return len(self.beacon_ids)

    @property
    def pose(self) -> np.ndarray:
        """(3,) robot pose estimate ``[x_m, y_m, φ_rad]``."""
        return self.mean[:POSE_DIM].copy()

    @property
    def beacons_xy(self) -> np.ndarray:
        """(m, 2) beacon position estimates, m, in state order."""
        return self.mean[POSE_DIM:].reshape(-1, BEACON_DIM).copy()

    @property
    def trace_per_state(self) -> float:
        """``tr(P)/M``, the paper's Table I figure."""
        return float(np.trace(self.cov)) / self.n_states

    def index_of(self, beacon_id: int) -> int:
        """Position of ``beacon_id`` among the beacons (0-based)."""
        try:
            return self.beacon_ids.index(int(beacon_id))
        except ValueError:
            raise SlamArgumentError(
                f"SlamEstimate: beacon {beacon_id} is not mapped; mapped are {self.beacon_ids}"
            ) from None

    def beacon_cov(self, beacon_id: int) -> np.ndarray:
        """(2, 2) marginal covariance of one beacon, m²."""
        s = POSE_DIM + BEACON_DIM * self.index_of(beacon_id)
        return self.cov[s : s + BEACON_DIM, s : s + BEACON_DIM].copy()


def _check_estimate(owner: str, estimate) -> SlamEstimate:
    if not isinstance(estimate, SlamEstimate):
        raise SlamArgumentError(f"{owner}: estimate must be a SlamEstimate, got {type(estimate).__name__}")
    return estimate


def predict(estimate: SlamEstimate, motion: MotionModel, speed_mps: float, turn_rate_radps: float) -> SlamEstimate:
    """One EKF prediction with control ``[v, γ]`` (S 5)–(S 6); beacons do not move.

    Only the robot rows and columns change: ``P_rr ← F P_rr Fᵀ + G Σ Gᵀ``, ``P_rb ← F P_rb``.
    """
    est = _check_estimate("predict", estimate)
    if not isinstance(motion, MotionModel):
        raise SlamArgumentError(f"predict: motion must be a MotionModel, got {type(motion).__name__}")
    v = number("predict", "speed_mps", speed_mps)
    g = number("predict", "turn_rate_radps", turn_rate_radps)
    mean = est.mean.copy()
    mean[:POSE_DIM] = motion.step(est.mean[:POSE_DIM], v, g)
    F, G = motion.jacobians(est.mean[:POSE_DIM], v, g)
    P = est.cov.copy()
    P[:POSE_DIM, :] = F @ P[:POSE_DIM, :]
    P[:, :POSE_DIM] = P[:, :POSE_DIM] @ F.T
    P[:POSE_DIM, :POSE_DIM] += G @ motion.noise_cov @ G.T
    return SlamEstimate(mean, 0.5 * (P + P.T), est.beacon_ids)


def measurement_jacobian(mean: np.ndarray, sensor: RangeBearingSensor, rows: np.ndarray) -> np.ndarray:
    """Stacked (2k, n) Jacobian of the observations of the mapped beacons ``rows`` (indices)."""
    n = mean.shape[0]
    beacons = mean[POSE_DIM:].reshape(-1, BEACON_DIM)[rows]
    hp, hb = sensor.jacobians(mean[:POSE_DIM], beacons)
    H = np.zeros((BEACON_DIM * rows.size, n))
    for j, i in enumerate(rows):
        H[2 * j : 2 * j + 2, :POSE_DIM] = hp[j]
        s = POSE_DIM + BEACON_DIM * int(i)
        H[2 * j : 2 * j + 2, s : s + BEACON_DIM] = hb[j]
    return H


def update(
    estimate: SlamEstimate, sensor: RangeBearingSensor, observations: Sequence[BeaconObservation]
) -> SlamEstimate:
    """One EKF update with all observations of one time step (S 7)–(S 9), then initialise new beacons.

    Mapped beacons are updated together (one stacked measurement, Joseph form); beacons seen for
    the first time are then added with :func:`add_beacon`, in the order given. An empty list
    returns the estimate unchanged.
    """
    est = _check_estimate("update", estimate)
    if not isinstance(sensor, RangeBearingSensor):
        raise SlamArgumentError(f"update: sensor must be a RangeBearingSensor, got {type(sensor).__name__}")
    obs = list(observations)
    for i, o in enumerate(obs):
        if not isinstance(o, BeaconObservation):
            raise SlamArgumentError(
                f"update: observations[{i}] must be a BeaconObservation, got {type(o).__name__}"
            )
    ids = [o.beacon_id for o in obs]
    if len(set(ids)) != len(ids):
        raise SlamArgumentError(f"update: each beacon may be observed once per step, got ids {ids}")
    known = [o for o in obs if o.beacon_id in est.beacon_ids]
    new = [o for o in obs if o.beacon_id not in est.beacon_ids]
    if known:
        rows = np.array([est.index_of(o.beacon_id) for o in known])
        H = measurement_jacobian(est.mean, sensor, rows)
        z = np.concatenate([o.z for o in known])
        beacons = est.mean[POSE_DIM:].reshape(-1, BEACON_DIM)[rows]
        zhat = sensor.measure(est.mean[:POSE_DIM], beacons).reshape(-1)
        nu = z - zhat
        nu[1::2] = wrap_angle(nu[1::2])
        R = np.kron(np.eye(len(known)), sensor.noise_cov)
        P = est.cov
        PHt = P @ H.T
        S = H @ PHt + R
        K = np.linalg.solve(S, PHt.T).T
        mean = est.mean + K @ nu
        mean[2] = wrap_angle(mean[2])
        A = np.eye(est.n_states) - K @ H
        P = A @ P @ A.T + K @ R @ K.T
        est = SlamEstimate(mean, 0.5 * (P + P.T), est.beacon_ids)
    for o in new:
        est = add_beacon(est, sensor, o)
    return est


def add_beacon(estimate: SlamEstimate, sensor: RangeBearingSensor, observation: BeaconObservation) -> SlamEstimate:
    """Augment the state with a beacon seen for the first time (inverse observation model).

    ``b = p + r [cos(φ+θ), sin(φ+θ)]``; ``P_bb = G_p P_rr G_pᵀ + G_z R G_zᵀ``, ``P_bx = G_p P_r·``.
    The new covariance is positive definite when the old one is, since ``G_z R G_zᵀ`` is
    (``det G_z = r``, so ``r > 0`` is required).
    """
    est = _check_estimate("add_beacon", estimate)
    if not isinstance(observation, BeaconObservation):
        raise SlamArgumentError(
            f"add_beacon: observation must be a BeaconObservation, got {type(observation).__name__}"
        )
    if observation.beacon_id in est.beacon_ids:
        raise SlamArgumentError(f"add_beacon: beacon {observation.beacon_id} is already mapped")
    if not observation.range_m > 0.0:
        raise SlamArgumentError(
            f"add_beacon: beacon {observation.beacon_id} needs a range > 0 to be initialised, "
            f"got {observation.range_m}"
        )
    pose = est.mean[:POSE_DIM]
    b = sensor.inverse(pose, observation.z)
    gp, gz = sensor.inverse_jacobians(pose, observation.z)
    P = est.cov
    cross = gp @ P[:POSE_DIM, :]
    pbb = gp @ P[:POSE_DIM, :POSE_DIM] @ gp.T + gz @ sensor.noise_cov @ gz.T
    n = est.n_states
    out = np.empty((n + BEACON_DIM, n + BEACON_DIM))
    out[:n, :n] = P
    out[n:, :n] = cross
    out[:n, n:] = cross.T
    out[n:, n:] = 0.5 * (pbb + pbb.T)
    return SlamEstimate(np.concatenate([est.mean, b]), out, est.beacon_ids + (observation.beacon_id,))


def observations_from_array(z: np.ndarray, seen: np.ndarray, beacon_ids: Sequence[int]) -> list[BeaconObservation]:
    """``BeaconObservation`` list from :meth:`RangeBearingSensor.simulate`'s ``(z, seen)``."""
    return [
        BeaconObservation(int(beacon_ids[i]), float(z[i, 0]), float(z[i, 1]))
        for i in range(len(beacon_ids))
        if seen[i]
    ]


class SlamEKF:
    """Holder of the current :class:`SlamEstimate` for a process loop (odometry in, beacons in).

    Args:
        motion: the process model (its ``dt_s`` is the prediction step).
        sensor: the beacon sensor.
        pose0: (3,) initial pose estimate.
        pose_cov0: (3, 3) initial pose covariance, SPD.
    """

    def __init__(self, motion: MotionModel, sensor: RangeBearingSensor, pose0, pose_cov0) -> None:
        if not isinstance(motion, MotionModel) or not isinstance(sensor, RangeBearingSensor):
            raise SlamArgumentError("SlamEKF: needs a MotionModel and a RangeBearingSensor")
        self.motion = motion
        self.sensor = sensor
        self.estimate = SlamEstimate.initial(pose0, pose_cov0)

    def predict(self, speed_mps: float, turn_rate_radps: float) -> SlamEstimate:
        self.estimate = predict(self.estimate, self.motion, speed_mps, turn_rate_radps)
        return self.estimate

    def update(self, observations: Sequence[BeaconObservation]) -> SlamEstimate:
        self.estimate = update(self.estimate, self.sensor, observations)
        return self.estimate
