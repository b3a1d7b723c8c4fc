"""The shape of a tick (testbed.tick_loop): hooks in the documented order, every tick, with the
pose each hook must see. The simulator here is a stand-in: this tests the loop, not the physics."""

from types import SimpleNamespace

import numpy as np

from testbed.tick_loop import Participant, run_ticks


class StandInSim:
    def __init__(self):
        self.t_s, self.k = 0.0, 0

    def poses(self):
        return np.array([[self.k, 0.0, 0.0]])

    def step_tick(self):
        self.k += 1
        self.t_s = self.k / 100
        return SimpleNamespace(tick=self.k - 1, t_s=self.t_s, pose=self.poses())


class Log:
    def __init__(self):
        self.calls = []


class Clock:
    def __init__(self, log):
        self.log = log

    def start(self, sim):
        self.log.calls.append(("start",))

    def begin(self, k, t, truth):
        self.log.calls.append(("begin", k, truth[0, 0]))

    def inputs(self, k, t):
        self.log.calls.append(("inputs", k))

    def after_physics(self, k, st):
        self.log.calls.append(("clock.after", k, st.pose[0, 0]))

    def end(self, k):
        self.log.calls.append(("end", k))


class Named(Participant):
    def __init__(self, name, log):
        self.name, self.log = name, log

    def before_physics(self, k, t, truth):
        self.log.calls.append((self.name + ".before", k, truth[0, 0]))

    def after_physics(self, st):
        self.log.calls.append((self.name + ".after", st.tick, st.pose[0, 0]))


def test_each_tick_runs_clock_sources_physics_clock_monitors_in_that_order():
    log = Log()
    run_ticks(StandInSim(), 2, Clock(log), [Named("a", log), Named("b", log)])
    tick = lambda k: [("begin", k, k), ("a.before", k, k), ("b.before", k, k), ("inputs", k),  # noqa: E731
                      ("clock.after", k, k + 1), ("a.after", k, k + 1), ("b.after", k, k + 1), ("end", k)]
    assert log.calls == [("start",), *tick(0), *tick(1)]


def test_a_participant_needs_only_the_hooks_it_uses():
    p = Participant()
    result = {}
    p.finish(result)
    assert result == {}
    run_ticks(StandInSim(), 3, Clock(Log()), [p])
