"""An estimator of one's own: a complementary filter, beside the thesis's Kalman filter.

Dead reckoning from the encoders and the gyro (its zero calibrated while the robot stands
still), pulled towards each mocap pose by a fixed fraction `gain`: the steady-state form of a
Kalman filter with constant gains, the filter many small robots run. Its covariance is not
propagated; it reports the steady-state spread it was tuned for (`sigma_m`, `sigma_rad`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from testbed.plugin import Estimate, Estimator, Odometry, Pose, Setup


@dataclass(frozen=True)
class Params:
    gain: float = 0.2            # fraction of each mocap innovation taken [-]
    settle_s: float = 1.0        # stand still this long at the start to calibrate the gyro zero [s]
    halt_after_s: float = 0.5    # no accepted mocap pose for this long: halt [s]
    sigma_m: float = 0.01        # reported position spread [m]
    sigma_rad: float = 0.02      # reported heading spread [rad]

    def __post_init__(self) -> None:
        if not 0.0 < self.gain <= 1.0:
            raise ValueError(f"gain must be in (0, 1], got {self.gain}")


class Complementary(Estimator):
    Params = Params

    def __init__(self, params: Params, setup: Setup) -> None:
        self.p = params
        self.counts_per_m = setup.robot.limits.counts_per_m
        self.track_m = setup.robot.limits.track_width_eff_m
        self.x = np.zeros(3)
        self.have_pose = False
        self.t = None
        self.last_counts = None
        self.gyro_sum, self.gyro_n, self.gyro_zero = 0.0, 0, None
        self.last_fix_t = -math.inf
        self.rejected = 0

    def predict(self, t_s: float, odometry: Odometry) -> None:
        rate = sum(odometry.gyro_radps) / len(odometry.gyro_radps) if odometry.gyro_radps else 0.0
        counts = (odometry.left_counts, odometry.right_counts)
        last, self.last_counts = self.last_counts, counts
        t_prev, self.t = self.t, t_s
        if self.gyro_zero is None:          # standing still: the gyro reads its own bias
            self.gyro_sum += rate
            self.gyro_n += 1
            if t_s >= self.p.settle_s:
                self.gyro_zero = self.gyro_sum / max(1, self.gyro_n)
            return
        if last is None or t_prev is None or not t_s > t_prev:
            return
        ds = ((counts[0] - last[0]) + (counts[1] - last[1])) / (2.0 * self.counts_per_m)
        th = self.x[2]
        self.x += (ds * math.cos(th), ds * math.sin(th), (rate - self.gyro_zero) * (t_s - t_prev))

    def correct(self, t_s: float, mocap: Pose | None) -> bool:
        if mocap is None:
            return False
        z = np.array([mocap.x_m, mocap.y_m, mocap.yaw_rad])
        if not self.have_pose or self.gyro_zero is None:
            self.x, self.have_pose = z, True     # before moving: take the camera's pose as it is
        else:
            nu = z - self.x
            nu[2] = math.remainder(nu[2], math.tau)
            if math.hypot(nu[0], nu[1]) > 0.3:  # another robot's marker, a reflection: not ours
                self.rejected += 1
                return False
            self.x = self.x + self.p.gain * nu
        self.last_fix_t = t_s
        return True

    def estimate(self, t_s: float) -> Estimate:
        s, r = self.p.sigma_m ** 2, self.p.sigma_rad ** 2
        stale = t_s - self.last_fix_t > self.p.halt_after_s
        return Estimate(Pose(*map(float, self.x)), np.diag([s, s, r]), valid=self.have_pose,
                        calibrating=self.gyro_zero is None, halt="mocap_stale" if stale and self.have_pose else None)

    def counters(self) -> dict[str, int]:
        return {"gate_rejections": self.rejected}
