"""Yaw unwrapping, the 0.25 rad gate, encoder speed and gyro calibration."""

import math

import numpy as np
import pytest

from testbed.estimation.odometry import COUNTS_PER_M_THESIS, EncoderOdometry, GyroCalibrator
from testbed.estimation.yaw import YawGate, unwrap_to


@pytest.mark.parametrize(
    "measured, reference, expected",
    [
        (math.pi - 0.05, -math.pi + 0.05, -math.pi - 0.05),   # across +π going clockwise
        (-math.pi + 0.05, math.pi - 0.05, math.pi + 0.05),    # across -π going counter-clockwise
        (0.1, 4 * math.pi + 0.12, 4 * math.pi + 0.1),         # two turns accumulated
        (-3.0, -6 * math.pi - 3.1, -6 * math.pi - 3.0),
        (0.3, 0.2, 0.3),
    ],
)
def test_unwrap_nearest_branch(measured, reference, expected):
    assert unwrap_to(measured, reference) == pytest.approx(expected, abs=1e-12)


def test_unwrap_is_within_pi_of_reference():
    rng = np.random.default_rng(10)
    for m, r in zip(rng.uniform(-math.pi, math.pi, 500), rng.uniform(-30, 30, 500)):
        u = unwrap_to(m, r)
        assert abs(u - r) <= math.pi + 1e-12
        assert math.cos(u - m) == pytest.approx(1.0)


def test_gate_accepts_and_rejects_and_counts():
    gate = YawGate()
    ok, u = gate.check(math.pi - 0.1, -math.pi + 0.1)  # 0.2 rad apart across the cut
    assert ok and u == pytest.approx(-math.pi - 0.1)
    ok, _ = gate.check(0.26, 0.0)
    assert not ok
    ok, _ = gate.check(-0.249, 0.0)
    assert ok
    ok, _ = gate.check(0.25, 0.0)  # the thesis accepts only < 0.25
    assert not ok
    assert (gate.accepted, gate.rejected) == (2, 2)


def test_gate_reacquire_option():
    gate = YawGate(reacquire_after=3)
    results = [gate.check(1.0, 0.0)[0] for _ in range(5)]
    assert results == [False, False, False, True, False]
    assert gate.reacquired == 1 and gate.rejected == 4
    thesis = YawGate()
    assert not any(thesis.check(1.0, 0.0)[0] for _ in range(10))


def test_encoder_speed_from_counts():
    odo = EncoderOdometry()
    assert COUNTS_PER_M_THESIS == pytest.approx(193 / 0.3048)
    assert odo.update(0.0, 100, 200) == 0.0  # first sample: no speed yet
    # 1 ms later: +0.3 mm left, +0.5 mm right, as counts.
    v = odo.update(0.001, 100 + 0.0003 * COUNTS_PER_M_THESIS, 200 + 0.0005 * COUNTS_PER_M_THESIS)
    assert v == pytest.approx(0.4)
    assert odo.side_speeds_mps == pytest.approx((0.3, 0.5))


def test_encoder_glitch_keeps_previous_speed():
    odo = EncoderOdometry(counts_per_m=1000.0)
    odo.update(0.0, 0, 0)
    odo.update(0.01, 5, 5)  # 0.5 m/s
    v = odo.update(0.02, 5 + 65536, 10)  # roll-over on the left
    assert v == pytest.approx(0.5)
    assert odo.glitches == 1


def test_gyro_calibration_removes_bias():
    rng = np.random.default_rng(11)
    bias = 0.037
    cal = GyroCalibrator(settle_s=6.0)
    t = 0.0
    done = False
    while not done:
        # Settling transient in the first second: ignored by the first third of the window.
        rate = bias + rng.normal(0.0, 0.01) + (0.5 if t < 1.0 else 0.0)
        done = cal.add(t, rate)
        t += 0.001
    assert t == pytest.approx(6.0, abs=0.002)
    assert cal.zero_radps == pytest.approx(bias, abs=0.002)
    assert abs(cal.residual_radps) < 0.002
    assert cal.corrected(bias + 0.2) == pytest.approx(0.2, abs=0.002)


def test_gyro_calibration_needs_samples_in_window():
    cal = GyroCalibrator(settle_s=1.0)
    cal.add(0.0, 0.1)
    with pytest.raises(RuntimeError, match="averaging window"):
        cal.add(1.5, 0.1)
