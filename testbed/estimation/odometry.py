"""Odometry for the thesis filter: speed from encoder counts, turn rate from the gyro (SPEC §3, §5).

The thesis takes v from the encoders, v = (v_left + v_right)/2, and ω from the z gyro minus its
zero, calibrated while the robot stands still at the start (``SETTLETIME`` = 6000 ticks of 1 ms:
the first third is ignored while the gyro settles, the second third is averaged to give the zero,
the last third measures what bias is left). Its encoders give 193 counts per foot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

COUNTS_PER_M_THESIS = 193.0 / 0.3048  # 193 counts per foot ≈ 633.2 counts/m


@dataclass
class EncoderOdometry:
    """Speed from successive encoder counts.

    counts_per_m: encoder counts per metre of wheel travel.
    max_speed_mps: a side speed above this is a glitch (the thesis's roll-over check, 10 m/s):
        the previous speed of that side is used and ``glitches`` counts it.
    """

    counts_per_m: float = COUNTS_PER_M_THESIS
    max_speed_mps: float = 10.0
    glitches: int = field(default=0, init=False)
    _last: tuple[float, float, float] | None = field(default=None, init=False, repr=False)
    _v_side: tuple[float, float] = field(default=(0.0, 0.0), init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.counts_per_m > 0.0:
            raise ValueError(f"EncoderOdometry: counts_per_m must be positive, got {self.counts_per_m!r}")

    def update(self, t_s: float, left_counts: float, right_counts: float) -> float:
        """Record a sample (time in s, cumulative counts per side); return v (m/s) since the last one.

        The first sample, or one not later than the last, gives 0 m/s.
        """
        last = self._last
        self._last = (t_s, float(left_counts), float(right_counts))
        if last is None or not t_s > last[0]:
            return 0.0
        dt = t_s - last[0]
        v = []
        for i, counts in enumerate((left_counts, right_counts)):
            vi = (counts - last[1 + i]) / (self.counts_per_m * dt)
            if abs(vi) > self.max_speed_mps:
                self.glitches += 1
                vi = self._v_side[i]
            v.append(vi)
        self._v_side = (v[0], v[1])
        return 0.5 * (v[0] + v[1])

    @property
    def side_speeds_mps(self) -> tuple[float, float]:
        """(left, right) speeds of the last update (m/s)."""
        return self._v_side


@dataclass
class GyroCalibrator:
    """Gyro zero from a stand-still window, like the thesis's SETTLETIME logic.

    settle_s: window length from the first sample (s); thesis 6 s. Samples in its first third are
        ignored (settling), the mean of the second third is the zero, and the mean of
        (rate − zero) over the last third is ``residual_radps`` (the thesis integrates it as
        ``gyro_drift``; here it is only reported).
    """

    settle_s: float = 6.0
    zero_radps: float = field(default=0.0, init=False)
    residual_radps: float = field(default=0.0, init=False)
    done: bool = field(default=False, init=False)
    _t0: float | None = field(default=None, init=False, repr=False)
    _sum_zero: float = field(default=0.0, init=False, repr=False)
    _n_zero: int = field(default=0, init=False, repr=False)
    _sum_res: float = field(default=0.0, init=False, repr=False)
    _n_res: int = field(default=0, init=False, repr=False)

    def __post_init__(self) -> None:
        if not (self.settle_s > 0.0 and math.isfinite(self.settle_s)):
            raise ValueError(f"GyroCalibrator: settle_s must be positive, got {self.settle_s!r}")

    def add(self, t_s: float, rate_radps: float) -> bool:
        """Feed one gyro sample; returns True once calibration is complete."""
        if self.done:
            return True
        if self._t0 is None:
            self._t0 = t_s
        phase = (t_s - self._t0) / self.settle_s
        if phase >= 1.0:
            if self._n_zero == 0:
                raise RuntimeError(
                    f"GyroCalibrator: no gyro sample fell in the averaging window ({self.settle_s / 3:.3f} s "
                    f"to {2 * self.settle_s / 3:.3f} s after the first); sample faster or lengthen settle_s"
                )
            self.residual_radps = self._sum_res / self._n_res if self._n_res else 0.0
            self.done = True
            return True
        if phase >= 2.0 / 3.0:
            if self._n_zero:
                self._sum_res += rate_radps - self._sum_zero / self._n_zero
                self._n_res += 1
        elif phase >= 1.0 / 3.0:
            self._sum_zero += rate_radps
            self._n_zero += 1
            self.zero_radps = self._sum_zero / self._n_zero
        return False

    def corrected(self, rate_radps: float) -> float:
        """Turn rate with the zero removed (rad/s)."""
        return rate_radps - self.zero_radps
