"""The agent's per-tick estimator: odometry + gyro + mocap through the thesis filter (SPEC §5).

Feed it, in time order, odometry samples (cumulative encoder counts per side and the z gyro rate,
with the sim time) and the robot's own mocap pose in the arena frame whenever a packet arrives.

Start-up, as in the thesis: for the first ``settle_s`` seconds of odometry the robot is meant to
stand still; the gyro zero is calibrated and the estimate is set to each mocap pose (no
filtering). Afterwards each odometry sample is a prediction step and each usable mocap pose an
update, unless a gate rejects it (each counted):

- the thesis's yaw gate: the unwrapped yaw 0.25 rad or more from the estimate;
- the innovation gate: the normalised innovation squared of the whole pose,
  ``nu^T S^-1 nu`` with ``nu = z - x``, above ``gate_chi2`` (a chi-square quantile for 3
  degrees of freedom). ``S`` is the gate's own, consistent model of how far a true pose can be
  from the prediction: the camera's accuracy, the odometry's drift since the newest accepted
  pose, and the robot's motion during the mocap's latency (the pose is applied as if it were
  current, as the thesis does), ``S = diag(sigma_m^2, sigma_m^2, sigma_rad^2) + age *
  diag(drift_m^2, drift_m^2, drift_rad^2) + diag((v tau)^2, (v tau)^2, (omega tau)^2)``. Not the filter's ``P + R``: the thesis's Q (0.1 m^2 per second of
  prediction) and R (1 m^2) are tunings that make the filter trust dead reckoning, its P (about
  0.03 m^2 at 100 Hz) is far larger than its real error (millimetres), and a gate on it would
  pass another robot's pose half a metre away. This catches a reflection, a swapped marker or
  another robot's pose.

A real mocap does produce runs of such poses, and after one the estimate may be the wrong one
(a swapped identity, a jump of the mocap origin): after ``relock_after`` consecutive rejected
poses the lock is lost, the robot must halt (``lock_lost``), and the estimator re-initialises
from the mocap once ``relock_frames`` consecutive poses agree with each other (each within
``relock_step_m`` / ``relock_step_rad`` of the previous one), and counts a relock.

``should_halt`` gives the thesis's 500 ms halt rule on the newest *accepted* pose (a stream
whose poses are all rejected is as stale as a silent one); the agent must also keep the robot
still while ``calibrating``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from testbed.control.base import Pose
from testbed.estimation.kalman import KalmanConfig, ThesisKalman
from testbed.estimation.odometry import COUNTS_PER_M_THESIS, EncoderOdometry, GyroCalibrator
from testbed.estimation.yaw import YawGate, unwrap_to
from testbed.plugin import Estimate, Estimator, Odometry, Setup


@dataclass(frozen=True)
class FusionConfig:
    """Estimator parameters (thesis values by default).

    kalman: filter matrices.
    counts_per_m: encoder counts per metre (thesis: 193 per foot).
    settle_s: stand-still gyro calibration at start (s; thesis SETTLETIME 6000 × 1 ms).
    yaw_gate_rad: reject a mocap pose whose unwrapped yaw is this far from the estimate (rad).
    reacquire_after: accept after this many consecutive rejections (None: never, thesis).
    halt_after_s: ``should_halt`` once the newest accepted mocap pose is older than this (s).
    max_speed_mps: encoder glitch threshold per side (m/s).
    gate_chi2: innovation gate threshold on the pose's normalised innovation squared (None: off).
        Default 16.27, the 99.9 % quantile of chi-square with 3 degrees of freedom.
    gate_sigma_m, gate_sigma_rad: the mocap's own accuracy per position axis (m) and in yaw (rad).
    gate_drift_m, gate_drift_rad: the odometry's drift (m/sqrt(s), rad/sqrt(s)) that widens the
        gate with the time since the newest accepted pose.
    gate_latency_s: the mocap latency (s) the gate allows for at the robot's current speed and
        turn rate.
    relock_after: consecutive rejected poses after which the lock is lost (None: never).
    relock_frames: consecutive mutually consistent poses that re-initialise a lost estimate.
    relock_step_m, relock_step_rad: largest change between consecutive poses counted as consistent.
    """

    kalman: KalmanConfig = field(default_factory=KalmanConfig)
    counts_per_m: float = COUNTS_PER_M_THESIS
    settle_s: float = 6.0
    yaw_gate_rad: float = 0.25
    reacquire_after: int | None = None
    halt_after_s: float = 0.5
    max_speed_mps: float = 10.0
    gate_chi2: float | None = 16.27
    gate_sigma_m: float = 0.01
    gate_sigma_rad: float = 0.02
    gate_drift_m: float = 0.05
    gate_drift_rad: float = 0.05
    gate_latency_s: float = 0.05
    relock_after: int | None = 50
    relock_frames: int = 10
    relock_step_m: float = 0.05
    relock_step_rad: float = 0.1

    def __post_init__(self) -> None:
        if not self.halt_after_s > 0.0:
            raise ValueError(f"FusionConfig: halt_after_s must be positive, got {self.halt_after_s!r}")
        for name in ("gate_sigma_m", "gate_sigma_rad", "gate_drift_m", "gate_drift_rad", "relock_step_m", "relock_step_rad"):
            if not (getattr(self, name) > 0.0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"FusionConfig: {name} must be a finite number > 0, got {getattr(self, name)!r}")
        if self.gate_chi2 is not None and not self.gate_chi2 > 0.0:
            raise ValueError(f"FusionConfig: gate_chi2 must be > 0 or None, got {self.gate_chi2!r}")
        if self.relock_after is not None and self.relock_after < 1 or self.relock_frames < 1:
            raise ValueError(f"FusionConfig: relock_after and relock_frames must be >= 1, got "
                             f"{self.relock_after!r}, {self.relock_frames!r}")


@dataclass
class AgentEstimator:
    """One robot's estimator. Statistics are plain attributes (counts since construction):

    predictions, updates: Kalman steps taken.
    mocap_received: mocap packets seen (``add_mocap`` calls, usable or not).
    mocap_unusable: packets whose own entry was missing (None) or non-finite.
    yaw_rejections: own poses rejected by the 0.25 rad gate.
    gate_rejections: own poses rejected by the innovation gate.
    reacquisitions: gate overrides after ``reacquire_after`` rejections.
    calibration_poses: mocap poses copied into the estimate while calibrating.
    lock_lost: True from ``relock_after`` consecutive rejections until a relock.
    relocks: re-initialisations from consistent mocap after a lost lock.
    """

    config: FusionConfig = field(default_factory=FusionConfig)

    def __post_init__(self) -> None:
        c = self.config
        self.filter = ThesisKalman(c.kalman)
        self.odometry = EncoderOdometry(counts_per_m=c.counts_per_m, max_speed_mps=c.max_speed_mps)
        self.gyro = GyroCalibrator(settle_s=c.settle_s)
        self.gate = YawGate(threshold_rad=c.yaw_gate_rad, reacquire_after=c.reacquire_after)
        self.initialised = False  # True once a mocap pose has set the estimate
        self.last_mocap_t_s: float | None = None      # newest packet, usable or not
        self.last_accepted_t_s: float | None = None   # newest pose that set or updated the estimate
        self.consecutive_rejections = 0
        self.lock_lost = False
        self.relocks = 0
        self.gate_rejections = 0
        self._candidates: list[np.ndarray] = []       # while lost: the run of consistent poses
        self._gate_r = np.array([c.gate_sigma_m ** 2, c.gate_sigma_m ** 2, c.gate_sigma_rad ** 2])
        self._gate_drift = np.array([c.gate_drift_m ** 2, c.gate_drift_m ** 2, c.gate_drift_rad ** 2])
        self.last_odometry_t_s: float | None = None
        self.v_mps = 0.0
        self.omega_radps = 0.0
        self.predictions = 0
        self.updates = 0
        self.mocap_received = 0
        self.mocap_unusable = 0
        self.calibration_poses = 0

    @property
    def calibrating(self) -> bool:
        """True until the gyro zero is calibrated; the robot must stand still meanwhile."""
        return not self.gyro.done

    @property
    def yaw_rejections(self) -> int:
        return self.gate.rejected

    @property
    def reacquisitions(self) -> int:
        return self.gate.reacquired

    @property
    def state(self) -> np.ndarray:
        """(3,) [x_m, y_m, θ_rad] in the arena frame, θ unwrapped."""
        return self.filter.state

    @property
    def pose(self) -> Pose:
        """The estimate as a ``Pose`` with yaw wrapped to (−π, π]."""
        x, y, th = self.filter.state
        return Pose(float(x), float(y), float(th)).wrapped()

    @property
    def covariance(self) -> np.ndarray:
        return self.filter.covariance

    def add_odometry(self, t_s: float, left_counts: float, right_counts: float,
                     gyro_radps: float | Sequence[float]) -> None:
        """One odometry sample at sim time ``t_s`` (s).

        left_counts, right_counts: cumulative encoder counts per side.
        gyro_radps: z rate (rad/s, counter-clockwise positive), or the samples since the last
            call (their mean is used).
        """
        rate = float(np.mean(gyro_radps)) if np.ndim(gyro_radps) else float(gyro_radps)
        v = self.odometry.update(t_s, left_counts, right_counts)
        last = self.last_odometry_t_s
        self.last_odometry_t_s = t_s
        if self.calibrating:
            self.gyro.add(t_s, rate)
            self.v_mps, self.omega_radps = 0.0, 0.0
            return
        self.v_mps, self.omega_radps = v, self.gyro.corrected(rate)
        if last is None or not t_s > last:
            return
        self.filter.predict(self.v_mps, self.omega_radps, t_s - last)
        self.predictions += 1

    def add_mocap(self, t_s: float, pose_arena: np.ndarray | Sequence[float] | None) -> bool:
        """A mocap packet arrived at ``t_s`` (s) with this robot's pose in the arena frame
        [x_m, y_m, yaw_rad], or None when its own entry was untracked/discarded.

        Returns True when the pose changed the estimate (copied while calibrating, a Kalman
        update, or a relock). Any call, even with None, counts as a packet received; only an
        accepted pose resets the age ``should_halt`` looks at.
        """
        self.mocap_received += 1
        self.last_mocap_t_s = t_s
        if pose_arena is None:
            self.mocap_unusable += 1
            return False
        z = np.asarray(pose_arena, dtype=float).reshape(3)
        if not np.all(np.isfinite(z)):
            self.mocap_unusable += 1
            return False
        if self.calibrating or not self.initialised:
            # While standing still the estimate simply follows the mocap (thesis). Also the first
            # pose ever seen initialises the estimate, whenever it comes.
            yaw = unwrap_to(z[2], self.filter.state[2]) if self.initialised else z[2]
            self.filter.reset(np.array([z[0], z[1], yaw]))
            self.initialised = True
            self.calibration_poses += 1
            self.last_accepted_t_s = t_s
            return True
        if self.lock_lost:
            return self._try_relock(t_s, z)
        # The thesis's yaw gate first (its count keeps the thesis's meaning), then the whole pose.
        ok, yaw = self.gate.check(z[2], float(self.filter.state[2]))
        if not ok:
            return self._rejected()
        z = np.array([z[0], z[1], yaw])
        if self.config.gate_chi2 is not None and self.innovation_nis(t_s, z) > self.config.gate_chi2:
            self.gate_rejections += 1
            return self._rejected()
        self.filter.update(z)
        self.updates += 1
        self.consecutive_rejections = 0
        self.last_accepted_t_s = t_s
        return True

    def innovation_nis(self, t_s: float, z: np.ndarray) -> float:
        """Normalised innovation squared of pose z (yaw unwrapped) at t_s under the gate's S."""
        nu = np.asarray(z, dtype=float) - self.filter.state
        age = max(0.0, t_s - self.last_accepted_t_s) if self.last_accepted_t_s is not None else 0.0
        tau = self.config.gate_latency_s
        moved = np.array([(self.v_mps * tau) ** 2, (self.v_mps * tau) ** 2, (self.omega_radps * tau) ** 2])
        return float(np.sum(nu * nu / (self._gate_r + age * self._gate_drift + moved)))

    def _rejected(self) -> bool:
        self.consecutive_rejections += 1
        if self.config.relock_after is not None and self.consecutive_rejections >= self.config.relock_after:
            self.lock_lost = True
            self._candidates = []
        return False

    def _try_relock(self, t_s: float, z: np.ndarray) -> bool:
        """While the lock is lost: re-initialise once relock_frames consecutive poses agree."""
        c = self.config
        if self._candidates:
            prev = self._candidates[-1]
            step = math.hypot(z[0] - prev[0], z[1] - prev[1])
            turn = abs(unwrap_to(z[2], prev[2]) - prev[2])
            if step > c.relock_step_m or turn > c.relock_step_rad:
                self._candidates = []
        self._candidates.append(z)
        if len(self._candidates) < c.relock_frames:
            return False
        self.filter.reset(np.array([z[0], z[1], unwrap_to(z[2], float(self.filter.state[2]))]),
                          covariance=np.array(c.kalman.p0, dtype=float))
        self.lock_lost = False
        self.consecutive_rejections = 0
        self._candidates = []
        self.relocks += 1
        self.last_accepted_t_s = t_s
        return True

    def mocap_age_s(self, t_s: float) -> float:
        """Time since the newest accepted mocap pose (s); inf if none yet."""
        if self.last_accepted_t_s is None:
            return math.inf
        return t_s - self.last_accepted_t_s

    def should_halt(self, t_s: float) -> bool:
        """True while calibrating, while the lock is lost, or when the newest accepted mocap pose
        is older than ``halt_after_s``."""
        return self.calibrating or self.lock_lost or self.mocap_age_s(t_s) > self.config.halt_after_s


class ThesisFusion(Estimator):
    """The ``thesis_kalman`` estimator plug-in (the default): ``AgentEstimator`` behind the
    estimator interface. Its parameters are the agent block's (``kalman``, ``mocap_gate``,
    ``settle_s``, ``yaw_gate_rad``, ``halt_after_s``), so ``estimator_params`` stays empty; a
    unit test without a scenario gets ``FusionConfig()``'s thesis values."""

    def __init__(self, params: None, setup: Setup) -> None:
        config = FusionConfig()
        if setup.scenario is not None:
            from ..runtime.config import fusion_config
            config = fusion_config(setup.scenario, setup.scenario.robots[setup.robot.index])
        self.est = AgentEstimator(config)

    def predict(self, t_s: float, odometry: Odometry) -> None:
        self.est.add_odometry(t_s, odometry.left_counts, odometry.right_counts, list(odometry.gyro_radps) or 0.0)

    def correct(self, t_s: float, mocap: Pose | None) -> bool:
        return self.est.add_mocap(t_s, None if mocap is None else np.array([mocap.x_m, mocap.y_m, mocap.yaw_rad]))

    def estimate(self, t_s: float) -> Estimate:
        est = self.est
        x, y, yaw = (float(v) for v in est.state)
        halt = "mocap_lost" if est.lock_lost else "mocap_stale" if est.should_halt(t_s) else None
        return Estimate(Pose(x, y, yaw), est.covariance, valid=est.initialised, calibrating=est.calibrating,
                        halt=None if est.calibrating else halt)

    def counters(self) -> dict[str, int]:
        est = self.est
        return {"yaw_rejections": est.yaw_rejections, "gate_rejections": est.gate_rejections, "relocks": est.relocks,
                "mocap_unusable": est.mocap_unusable}
