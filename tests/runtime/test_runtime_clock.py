"""The wall-clock deadline loop (realtime runs): exact long-run rate, and an honest account of
the deadlines a starved process reached late."""

from testbed.runtime import clock as clock_module
from testbed.runtime.clock import DeadlineClock


class _FakeTime:
    """monotonic() that only moves when sleep() or the test moves it."""

    def __init__(self):
        self.now = 100.0

    def monotonic(self):
        return self.now

    def sleep(self, s):
        self.now += s


def test_on_time_deadlines_keep_the_rate_and_count_nothing_late(monkeypatch):
    t = _FakeTime()
    monkeypatch.setattr(clock_module, "time", t)
    c = DeadlineClock(0.01)
    for _ in range(100):
        assert c.wait_next() == 0.0
        t.now += 0.002  # work shorter than a period
    r = c.report()
    assert abs(t.now - 100.0 - 1.002) < 1e-9  # deadlines on t0 + k * period: no drift from the work
    assert r == {"period_s": 0.01, "deadlines": 100, "late": 0, "max_lag_s": 0.0, "behind_now": 0}


def test_a_starved_loop_reports_its_lag_and_catches_up(monkeypatch):
    t = _FakeTime()
    monkeypatch.setattr(clock_module, "time", t)
    c = DeadlineClock(0.01)
    for _ in range(10):
        c.wait_next()
    t.now += 0.055  # kept off the CPU for five and a half periods
    assert c.report()["behind_now"] == 5
    lags = [c.wait_next() for _ in range(6)]  # no sleeping while behind: one deadline per call
    assert abs(lags[0] - 0.045) < 1e-9 and lags[-1] == 0.0
    r = c.report()
    assert r["late"] == 4 and abs(r["max_lag_s"] - 0.045) < 1e-9 and r["behind_now"] == 0
