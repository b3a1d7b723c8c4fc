"""Yaw unwrapping and the thesis's 0.25 rad jump gate (SPEC §4, thesis Appendix A).

The mocap reports yaw in (−π, π]; the filter's θ is unwrapped (it counts whole turns). The
thesis's long quadrant ladder picks the 2π branch of the measurement closest to the estimate;
``unwrap_to`` does the same in one line. Its gate then drops the robot's own measurement when
the unwrapped yaw still differs from the estimate by 0.25 rad (≈ 15°) or more, and counts it.

The thesis gate never recovers an estimate that has drifted more than 0.25 rad from the truth
(every later measurement is rejected). ``YawGate.reacquire_after`` optionally accepts a
measurement after that many consecutive rejections; the default (None) is the thesis's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

TWO_PI = 2.0 * math.pi


def unwrap_to(measured_rad: float, reference_rad: float) -> float:
    """The value measured_rad + 2πk (k whole) nearest to reference_rad (radians)."""
    return measured_rad + TWO_PI * round((reference_rad - measured_rad) / TWO_PI)


@dataclass
class YawGate:
    """Accepts or rejects a measured yaw against the current estimate, counting both.

    threshold_rad: largest accepted |unwrapped − estimate| (exclusive, as the thesis's ``<``).
    reacquire_after: accept after this many consecutive rejections (None: never, thesis).
    """

    threshold_rad: float = 0.25
    reacquire_after: int | None = None
    accepted: int = field(default=0, init=False)
    rejected: int = field(default=0, init=False)
    reacquired: int = field(default=0, init=False)
    consecutive_rejections: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not self.threshold_rad > 0.0:
            raise ValueError(f"YawGate: threshold_rad must be positive, got {self.threshold_rad!r}")
        if self.reacquire_after is not None and self.reacquire_after < 1:
            raise ValueError(f"YawGate: reacquire_after must be >= 1 or None, got {self.reacquire_after!r}")

    def check(self, measured_rad: float, estimate_rad: float) -> tuple[bool, float]:
        """(accepted, unwrapped measurement). Updates the counters."""
        unwrapped = unwrap_to(measured_rad, estimate_rad)
        if abs(unwrapped - estimate_rad) < self.threshold_rad:
            self.accepted += 1
            self.consecutive_rejections = 0
            return True, unwrapped
        if self.reacquire_after is not None and self.consecutive_rejections >= self.reacquire_after:
            self.reacquired += 1
            self.consecutive_rejections = 0
            return True, unwrapped
        self.rejected += 1
        self.consecutive_rejections += 1
        return False, unwrapped
