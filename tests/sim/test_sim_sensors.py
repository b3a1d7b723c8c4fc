"""Encoders, gyro and motor model in isolation."""

import numpy as np

from testbed.robot.motor import motor_torque
from testbed.robot.sensors import Gyro, encoder_counts
from testbed.scenario.schema import FOOT_M


def test_encoder_counts_are_quantised_at_193_per_foot():
    cpm = np.array([193.0 / FOOT_M])
    r = 0.05
    one_foot_angle = FOOT_M / r
    counts = encoder_counts(np.array([[one_foot_angle, -one_foot_angle / 2]]), r, cpm)
    assert counts.dtype == np.int64
    assert counts[0, 0] in (192, 193)  # floor of 193.0 up to rounding
    assert counts[0, 1] == -97          # floor(-96.5)
    tiny = encoder_counts(np.array([[0.5 / cpm[0] / r, 0.0]]), r, cpm)
    assert tiny[0, 0] == 0             # half a count is not a count


def test_gyro_bias_noise_and_walk():
    rng = np.random.default_rng(0)
    dt = 1e-3
    g = Gyro(np.array([0.02, -0.01]), np.array([0.005, 0.005]), np.array([0.0, 0.0]), dt, rng)
    samples = np.array([g.sample(np.array([1.0, 0.0])) for _ in range(20000)])
    assert np.allclose(samples.mean(axis=0), [1.02, -0.01], atol=0.002)
    assert np.allclose(samples.std(axis=0), 0.005 / np.sqrt(dt), rtol=0.05)
    walk = Gyro(np.zeros(1), np.zeros(1), np.array([0.01]), dt, np.random.default_rng(1))
    ends = []
    for _ in range(200):
        walk.bias[:] = 0
        for _ in range(100):
            walk.sample(np.zeros(1))
        ends.append(walk.bias[0])
    # Random walk: std after T seconds is intensity * sqrt(T) = 0.01 * sqrt(0.1).
    assert np.std(ends) == np.clip(np.std(ends), 0.0025, 0.0040)


def test_motor_torque_falls_linearly_with_speed_and_is_limited():
    stall, w0 = 0.25, 15.0
    assert motor_torque(np.array(1.0), np.array(0.0), stall, w0) == stall
    assert np.isclose(motor_torque(np.array(1.0), np.array(7.5), stall, w0), stall / 2)
    assert np.isclose(motor_torque(np.array(1.0), np.array(15.0), stall, w0), 0.0)
    # Reversing at speed would draw more than stall current: the driver limits it.
    assert motor_torque(np.array(-1.0), np.array(10.0), stall, w0) == -stall
    assert motor_torque(np.array(3.0), np.array(0.0), stall, w0) == stall  # duty clipped to 1
