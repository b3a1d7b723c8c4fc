"""The robot's low-level firmware: command saturation, watchdog, and the thesis's inner PI
wheel-speed loop with its turn-coupling term (thesis eq. 21-22), run at physics rate.

In SI with counter-clockwise turns positive:
    turn = omega_ref * W_eff
    e_s  = turn - (v_R - v_L)
    e_L  = v_ref - v_L - k_turn e_s,     e_R = v_ref - v_R + k_turn e_s
    duty = kp e + ki integral(e)
(The thesis writes e_s = v_2 - v_1 + turn with its turn positive clockwise.) The wheel speeds
v_L, v_R are what the firmware can know: encoder-count differences, low-pass filtered.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .motor import motor_torque


@dataclass(frozen=True)
class FirmwareParams:
    """Per-robot firmware and motor constants, each shaped (N,)."""

    kp: np.ndarray
    ki: np.ndarray
    k_turn: np.ndarray
    track_width_eff_m: np.ndarray
    v_max_mps: np.ndarray
    omega_max_radps: np.ndarray
    watchdog_s: np.ndarray
    speed_filter_tau_s: np.ndarray
    counts_per_m: np.ndarray
    stall_torque_nm: np.ndarray
    no_load_speed_radps: np.ndarray

    @classmethod
    def from_models(cls, models) -> "FirmwareParams":
        """Stack scenario RobotModel objects into per-robot arrays."""
        def col(get):
            return np.array([float(get(m)) for m in models])
        return cls(
            kp=col(lambda m: m.firmware.kp),
            ki=col(lambda m: m.firmware.ki),
            k_turn=col(lambda m: m.firmware.k_turn),
            track_width_eff_m=col(lambda m: m.firmware.track_width_eff_m),
            v_max_mps=col(lambda m: m.firmware.v_max_mps),
            omega_max_radps=col(lambda m: m.firmware.omega_max_radps),
            watchdog_s=col(lambda m: m.firmware.watchdog_s),
            speed_filter_tau_s=col(lambda m: m.firmware.speed_filter_tau_s),
            counts_per_m=col(lambda m: m.encoder.counts_per_m),
            stall_torque_nm=col(lambda m: m.motor.stall_torque_nm),
            no_load_speed_radps=col(lambda m: m.motor.no_load_speed_radps),
        )


@dataclass
class FirmwareOutput:
    """What one firmware step produced, per robot and side (N, 2) unless noted."""

    torque_nm: np.ndarray
    duty: np.ndarray
    at_limit: np.ndarray         # bool: duty saturated or torque clipped by the current limit
    speed_est_mps: np.ndarray    # the firmware's own (filtered encoder) wheel-speed estimate
    ref_mps: np.ndarray          # the commanded (v, omega) after saturation, shape (N, 2)
    watchdog_tripped: np.ndarray # bool (N,)


class Firmware:
    """Firmware of N robots. State is explicit and all of it lives here."""

    def __init__(self, params: FirmwareParams, wheel_radius_m: float, dt_s: float):
        self.p = params
        self.r = float(wheel_radius_m)
        self.dt = float(dt_s)
        n = params.kp.shape[0]
        self.n = n
        self.cmd = np.zeros((n, 2))               # (v_mps, omega_radps) as received
        self.cmd_time_s = np.full(n, -np.inf)     # when the last fresh command arrived
        self.integral = np.zeros((n, 2))
        self.speed_est = np.zeros((n, 2))
        self.prev_counts: np.ndarray | None = None
        self.trips = np.zeros(n, dtype=int)       # how often the watchdog stopped each robot
        self._was_tripped = np.ones(n, dtype=bool)
        # Filter coefficient of the discrete first-order low-pass.
        self._alpha = self.dt / (params.speed_filter_tau_s + self.dt)

    def set_command(self, i: int, v_mps: float, omega_radps: float, t_s: float) -> None:
        """A fresh (v, omega) command for robot i arrived at time t_s."""
        self.cmd[i] = (v_mps, omega_radps)
        self.cmd_time_s[i] = t_s

    def step(self, t_s: float, counts: np.ndarray, wheel_speed_radps: np.ndarray) -> FirmwareOutput:
        """One firmware step at time t_s.

        counts: encoder counts (N, 2); wheel_speed_radps: true side wheel speed (N, 2), which
        only the motor model sees (back EMF), never the controller.
        """
        p = self.p
        tripped = (t_s - self.cmd_time_s) > p.watchdog_s
        self.trips += tripped & ~self._was_tripped
        self._was_tripped = tripped
        v_ref = np.clip(self.cmd[:, 0], -p.v_max_mps, p.v_max_mps)
        w_ref = np.clip(self.cmd[:, 1], -p.omega_max_radps, p.omega_max_radps)
        v_ref = np.where(tripped, 0.0, v_ref)
        w_ref = np.where(tripped, 0.0, w_ref)

        if self.prev_counts is None:
            self.prev_counts = counts.copy()
        raw = (counts - self.prev_counts) / (p.counts_per_m[:, None] * self.dt)
        self.prev_counts = counts.copy()
        self.speed_est += self._alpha[:, None] * (raw - self.speed_est)
        vl, vr = self.speed_est[:, 0], self.speed_est[:, 1]

        turn = w_ref * p.track_width_eff_m
        e_s = turn - (vr - vl)
        err = np.stack([v_ref - vl - p.k_turn * e_s, v_ref - vr + p.k_turn * e_s], axis=1)

        kp, ki = p.kp[:, None], p.ki[:, None]
        duty_raw = kp * err + ki * (self.integral + err * self.dt)
        # Conditional integration (anti-windup): stop integrating while the output is
        # saturated in the direction the error pushes, so the loop recovers without overshoot.
        saturated = (np.abs(duty_raw) >= 1.0) & (np.sign(duty_raw) == np.sign(err))
        self.integral = np.where(saturated, self.integral, self.integral + err * self.dt)
        duty = np.clip(duty_raw, -1.0, 1.0)

        stall = p.stall_torque_nm[:, None]
        tau = motor_torque(duty, wheel_speed_radps, stall, p.no_load_speed_radps[:, None])
        at_limit = (np.abs(duty_raw) >= 1.0) | (np.abs(tau) >= stall * (1 - 1e-9))
        return FirmwareOutput(
            torque_nm=tau, duty=duty, at_limit=at_limit, speed_est_mps=self.speed_est.copy(),
            ref_mps=np.stack([v_ref, w_ref], axis=1), watchdog_tripped=tripped,
        )
