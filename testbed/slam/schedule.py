"""When the steps of an active-SLAM mission happen on the control-tick clock (pure; shared by the
simulator, which measures, and the agent, which plans and counts the steps left).

The robot stands still while its gyro zero is calibrated (``settle_s``); the mission starts at the
first period boundary after that, ``t_0 = ⌈settle_s / T⌉ T``. Step j's beacons are measured at
``t_j = t_0 + j T`` (step 0: the first update, which maps the beacons, before the robot moves), and
step j's plan is made right after its update and holds until ``t_(j+1)``. The last step N is the
last one whose tick falls inside the run: it is updated but not planned from (the mission is over
and the robot stops), so the run's final estimate is that of step N, after N moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import SlamArgumentError


@dataclass(frozen=True)
class SlamSchedule:
    """first_tick: the tick of step 0; period_ticks: ticks per step; steps: N, the number of moves
    (steps 0 … N are measured; -1 when the run ends before step 0)."""

    first_tick: int
    period_ticks: int
    steps: int

    @classmethod
    def of(cls, duration_s: float, settle_s: float, period_s: float, control_hz: int) -> "SlamSchedule":
        """The schedule of a run of ``duration_s`` at ``control_hz`` ticks per second."""
        every = round(period_s * control_hz)
        if every < 1 or abs(period_s * control_hz - every) > 1e-9:
            raise SlamArgumentError(f"SlamSchedule: period_s={period_s} is not a whole number of control periods "
                                    f"(1/{control_hz} s)")
        n_ticks = round(duration_s * control_hz)
        first = every * math.ceil(round(settle_s * control_hz, 9) / every)
        steps = (n_ticks - 1 - first) // every if n_ticks - 1 >= first else -1
        return cls(first, every, steps)

    def step_at(self, tick: int) -> int | None:
        """The step measured at ``tick``, or None when no step falls there."""
        j, rest = divmod(tick - self.first_tick, self.period_ticks)
        return j if rest == 0 and 0 <= j <= self.steps else None

    def steps_left(self, step: int) -> int:
        """Moves still to go after step ``step``'s update (0 at the last step)."""
        return self.steps - step
