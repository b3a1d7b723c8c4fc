"""Pacing on the wall clock: sleep to absolute deadlines, so the rate does not drift.

A loop of sleep(period) runs slow by its own work time plus the sleep overshoot every period
(several percent at 100 Hz); sleeping until t0 + k * period keeps the long-run rate exact and
only jitters each tick.
"""

from __future__ import annotations

import time


# What report() holds: metrics.json's mocap_schedule in a realtime run.
REPORT_KEYS = ("period_s", "deadlines", "late", "max_lag_s", "behind_now")


class DeadlineClock:
    def __init__(self, period_s: float):
        self.period = float(period_s)
        self.t0 = time.monotonic()
        self.k = 0
        self.late = 0  # deadlines reached more than a period late: the next one was already due
        self.max_lag = 0.0  # the latest we got to a deadline [s]: how long the OS kept us off the CPU

    def wait_next(self) -> float:
        """Sleep until the next deadline; return how late we are past it [s] (0 if on time)."""
        self.k += 1
        target = self.t0 + self.k * self.period
        now = time.monotonic()
        if now < target:
            time.sleep(target - now)
            return 0.0
        if now - target > self.period:
            self.late += 1
        self.max_lag = max(self.max_lag, now - target)
        return now - target

    def report(self) -> dict:
        """The schedule kept so far: deadlines met or late, the worst lag, and how far behind it
        we are now (a stream that lags here was starved of CPU, it did not drift)."""
        now = time.monotonic()
        return {"period_s": self.period, "deadlines": self.k, "late": self.late, "max_lag_s": self.max_lag,
                "behind_now": max(0, int((now - self.t0) / self.period) - self.k)}
