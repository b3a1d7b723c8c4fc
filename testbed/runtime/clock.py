"""Pacing on the wall clock: sleep to absolute deadlines, so the rate does not drift.

A loop of sleep(period) runs slow by its own work time plus the sleep overshoot every period
(several percent at 100 Hz); sleeping until t0 + k * period keeps the long-run rate exact and
only jitters each tick.
"""

from __future__ import annotations

import time


class DeadlineClock:
    def __init__(self, period_s: float):
        self.period = float(period_s)
        self.t0 = time.monotonic()
        self.k = 0
        self.late = 0  # deadlines already past when we got to them

    def wait_next(self) -> float:
        """Sleep until the next deadline; return how late we are past it [s] (0 if on time)."""
        self.k += 1
        target = self.t0 + self.k * self.period
        now = time.monotonic()
        if now < target:
            time.sleep(target - now)
            return 0.0
        self.late += 1
        return now - target
