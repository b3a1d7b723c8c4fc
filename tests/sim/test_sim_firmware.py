"""The firmware and the gyro as pure array code, held to the laws written out one side at a time."""

import math

import numpy as np
import pytest

from testbed.robot.firmware import Firmware, FirmwareParams
from testbed.robot.sensors import Gyro, encoder_counts

DT = 1e-3
R = 0.05


def params(n: int) -> FirmwareParams:
    k = np.arange(n, dtype=float)
    return FirmwareParams(kp=2.0 + 0.1 * k, ki=10.0 - k, k_turn=3.0 + 0.5 * k, track_width_eff_m=np.full(n, 0.29),
                          v_max_mps=np.full(n, 0.5), omega_max_radps=np.full(n, 3.0), watchdog_s=np.full(n, 0.05),
                          speed_filter_tau_s=np.full(n, 0.02), counts_per_m=np.full(n, 633.202),
                          stall_torque_nm=np.full(n, 0.25) * (1 + 0.1 * k), no_load_speed_radps=np.full(n, 15.0))


class ScalarFirmware:
    """Thesis eq. 21-22 and the motor law for one robot, in plain floats (the README's formulas)."""

    def __init__(self, p: FirmwareParams, i: int):
        self.g = {f: float(getattr(p, f)[i]) for f in p.__dataclass_fields__}
        self.integral, self.est, self.prev = [0.0, 0.0], [0.0, 0.0], None
        self.cmd, self.cmd_t = (0.0, 0.0), -math.inf

    def step(self, t, counts, wheel_speed):
        g = self.g
        tripped = (t - self.cmd_t) > g["watchdog_s"]
        v = 0.0 if tripped else min(max(self.cmd[0], -g["v_max_mps"]), g["v_max_mps"])
        w = 0.0 if tripped else min(max(self.cmd[1], -g["omega_max_radps"]), g["omega_max_radps"])
        prev = self.prev if self.prev is not None else counts
        alpha = DT / (g["speed_filter_tau_s"] + DT)
        for s in (0, 1):
            raw = (counts[s] - prev[s]) / (g["counts_per_m"] * DT)
            self.est[s] += alpha * (raw - self.est[s])
        self.prev = counts
        vl, vr = self.est
        e_s = w * g["track_width_eff_m"] - (vr - vl)
        errors = (v - vl - g["k_turn"] * e_s, v - vr + g["k_turn"] * e_s)
        torque, limit = [], []
        for s, e in enumerate(errors):
            duty_raw = g["kp"] * e + g["ki"] * (self.integral[s] + e * DT)
            if not (abs(duty_raw) >= 1.0 and math.copysign(1, duty_raw) == math.copysign(1, e) and e != 0):
                self.integral[s] += e * DT
            duty = min(max(duty_raw, -1.0), 1.0)
            stall = g["stall_torque_nm"]
            tau = min(max(stall * (duty - wheel_speed[s] / g["no_load_speed_radps"]), -stall), stall)
            torque.append(tau)
            limit.append(abs(duty_raw) >= 1.0 or abs(tau) >= stall * (1 - 1e-9))
        return torque, limit, tripped


def test_firmware_steps_all_robots_as_the_scalar_law_does_each():
    n, steps_per_tick = 4, 10
    p = params(n)
    fw = Firmware(p, R, DT)
    ref = [ScalarFirmware(p, i) for i in range(n)]
    rng = np.random.default_rng(3)
    angles = np.zeros((n, 2))
    step, tripped_seen, saturated_seen = 0, set(), 0
    for tick in range(60):
        for i in range(n):
            # robot 3 goes silent after tick 20: its watchdog (50 ms) stops it mid-tick
            if i == 3 and tick > 20:
                continue
            v, w = rng.uniform(-0.8, 0.8), rng.uniform(-4, 4)  # beyond the saturation limits too
            fw.set_command(i, v, w, step * DT)
            ref[i].cmd, ref[i].cmd_t = (v, w), step * DT
        times = np.arange(step, step + steps_per_tick) * DT
        fw.plan(times)
        for k in range(steps_per_tick):
            angles = angles + rng.uniform(-3, 3, size=(n, 2)) / (R * p.counts_per_m[:, None])  # about 3 counts a step
            speed = rng.uniform(-16, 16, size=(n, 2))
            tau = fw.control(k, angles.copy(), speed)
            counts = encoder_counts(angles, R, p.counts_per_m)  # what the firmware reads
            for i in range(n):
                t_ref, lim_ref, tripped = ref[i].step(times[k], tuple(counts[i]), tuple(speed[i]))
                np.testing.assert_allclose(tau[i], t_ref, rtol=0, atol=1e-12)
                assert list(fw.at_limit[i]) == lim_ref
                assert fw.tripped[k, i] == tripped
                if tripped:
                    tripped_seen.add(i)
                    assert np.all(fw.ref_mps[k, i] == 0.0)
            saturated_seen += int(fw.at_limit.sum())
            step += 1
    assert tripped_seen == {3} and fw.trips[3] == 1 and fw.trips[:3].sum() == 0
    assert saturated_seen > 0, "the inputs never reached the duty or torque limit"


def test_step_is_a_plan_of_one_step_and_its_control():
    p = params(2)
    a, b = Firmware(p, R, DT), Firmware(p, R, DT)
    for fw in (a, b):
        fw.set_command(0, 0.3, 0.5, 0.0)
        fw.set_command(1, -0.2, -1.0, 0.0)
    angles = np.zeros((2, 2))
    for k in range(30):
        angles = angles + np.array([[1, 2], [-1, 0]]) / (R * 633.202)
        out = a.step(k * DT, angles, np.full((2, 2), 3.0))
        b.plan(np.array([k * DT]))
        tau = b.control(0, angles, np.full((2, 2), 3.0))
        assert np.array_equal(out.torque_nm, tau) and np.array_equal(out.duty, b.duty)
        assert np.array_equal(out.ref_mps, [[0.3, 0.5], [-0.2, -1.0]])


def test_gyro_block_gives_the_samples_of_one_call_per_step_bit_for_bit():
    bias, density, walk = np.array([0.02, -0.01, 0.0]), np.array([0.005, 0.004, 0.0]), np.array([0.01, 0.0, 0.02])
    one, block = (Gyro(bias, density, walk, DT, np.random.default_rng(9)) for _ in range(2))
    rates = np.random.default_rng(1).normal(size=(3, 10, 3))
    for tick in rates:
        expected = np.array([one.sample(r) for r in tick])
        got = block.sample_block(tick)
        assert np.array_equal(got, expected)
        assert np.array_equal(block.bias, one.bias)
    assert not np.array_equal(got[0], got[1]), "noise and walk should move the samples"


def test_control_refuses_a_step_outside_the_plan_and_wrongly_shaped_wheels():
    # The compiled loop does not check bounds: the call does, before it runs.
    fw = Firmware(params(2), R, DT)
    fw.plan(np.arange(3) * DT)
    with pytest.raises(IndexError, match="step 3 is not in the plan's 3 steps"):
        fw.control(3, np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"must be \(2, 2\) float arrays, got \(3, 2\)"):
        fw.control(0, np.zeros((3, 2)), np.zeros((3, 2)))
