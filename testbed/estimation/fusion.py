"""The agent's per-tick estimator: odometry + gyro + mocap through the thesis filter (SPEC §5).

Feed it, in time order, odometry samples (cumulative encoder counts per side and the z gyro rate,
with the sim time) and the robot's own mocap pose in the arena frame whenever a packet arrives.

Start-up, as in the thesis: for the first ``settle_s`` seconds of odometry the robot is meant to
stand still; the gyro zero is calibrated and the estimate is set to each mocap pose (no
filtering). Afterwards each odometry sample is a prediction step and each usable mocap pose an
update, unless its unwrapped yaw is 0.25 rad or more from the estimate (then it is rejected and
counted). ``mocap_age_s`` / ``should_halt`` give the thesis's 500 ms halt rule; the agent must
also keep the robot still while ``calibrating``.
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


@dataclass(frozen=True)
class FusionConfig:
    """Estimator parameters (thesis values by default).

    kalman: filter matrices.
    counts_per_m: encoder counts per metre (thesis: 193 per foot).
    settle_s: stand-still gyro calibration at start (s; thesis SETTLETIME 6000 × 1 ms).
    yaw_gate_rad: reject a mocap pose whose unwrapped yaw is this far from the estimate (rad).
    reacquire_after: accept after this many consecutive rejections (None: never, thesis).
    halt_after_s: ``should_halt`` once the last mocap packet is older than this (s).
    max_speed_mps: encoder glitch threshold per side (m/s).
    """

    kalman: KalmanConfig = field(default_factory=KalmanConfig)
    counts_per_m: float = COUNTS_PER_M_THESIS
    settle_s: float = 6.0
    yaw_gate_rad: float = 0.25
    reacquire_after: int | None = None
    halt_after_s: float = 0.5
    max_speed_mps: float = 10.0

    def __post_init__(self) -> None:
        if not self.halt_after_s > 0.0:
            raise ValueError(f"FusionConfig: halt_after_s must be positive, got {self.halt_after_s!r}")


@dataclass
class AgentEstimator:
    """One robot's estimator. Statistics are plain attributes (counts since construction):

    predictions, updates: Kalman steps taken.
    mocap_received: mocap packets seen (``add_mocap`` calls, usable or not).
    mocap_unusable: packets whose own entry was missing (None) or non-finite.
    yaw_rejections: own poses rejected by the 0.25 rad gate.
    reacquisitions: gate overrides after ``reacquire_after`` rejections.
    calibration_poses: mocap poses copied into the estimate while calibrating.
    """

    config: FusionConfig = field(default_factory=FusionConfig)

    def __post_init__(self) -> None:
        c = self.config
        self.filter = ThesisKalman(c.kalman)
        self.odometry = EncoderOdometry(counts_per_m=c.counts_per_m, max_speed_mps=c.max_speed_mps)
        self.gyro = GyroCalibrator(settle_s=c.settle_s)
        self.gate = YawGate(threshold_rad=c.yaw_gate_rad, reacquire_after=c.reacquire_after)
        self.initialised = False  # True once a mocap pose has set the estimate
        self.last_mocap_t_s: float | None = None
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

        Returns True when the pose changed the estimate (copied while calibrating, or a Kalman
        update). Any call, even with None, refreshes the mocap age: the thesis halts on a silent
        stream, not on an untracked robot.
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
            return True
        ok, yaw = self.gate.check(z[2], float(self.filter.state[2]))
        if not ok:
            return False
        self.filter.update(np.array([z[0], z[1], yaw]))
        self.updates += 1
        return True

    def mocap_age_s(self, t_s: float) -> float:
        """Time since the last mocap packet (s); inf if none yet."""
        if self.last_mocap_t_s is None:
            return math.inf
        return t_s - self.last_mocap_t_s

    def should_halt(self, t_s: float) -> bool:
        """True while calibrating or when the mocap stream is older than ``halt_after_s``."""
        return self.calibrating or self.mocap_age_s(t_s) > self.config.halt_after_s
