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


# Left and right signs of the turn-coupling term: e_L = v - v_L - k e_s, e_R = v - v_R + k e_s.
_TURN_SIGN = np.array([-1.0, 1.0])


class Firmware:
    """Firmware of N robots. State is explicit and all of it lives here.

    A control tick is ``plan(t_s)`` with the times of its physics steps (commands only change
    between ticks, so the watchdog and the saturated references of every step are known at
    its start), then ``control(k, counts, wheel_speed)`` once per physics step k. Every array
    operation covers all N robots: the numpy call, not the arithmetic, is what a step costs,
    so the loop runs as few of them as the maths allows (each constant pre-shaped (N, 2)).
    ``step`` is one plan and one control, for callers that step the firmware alone.
    """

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

        def side(a):
            return np.repeat(np.asarray(a, dtype=float)[:, None], 2, axis=1)
        self._alpha2 = side(self._alpha)
        self._speed_scale = side(params.counts_per_m * self.dt)  # counts per step at 1 m/s
        self._kp, self._ki = side(params.kp), side(params.ki)
        self._stall = side(params.stall_torque_nm)
        self._limit = self._stall * (1 - 1e-9)
        self._no_load = side(params.no_load_speed_radps)
        self._one, self._minus_one = np.ones((n, 2)), -np.ones((n, 2))
        self._dt2 = np.full((n, 2), self.dt)
        self._zero2 = np.zeros((n, 2))
        self.plan(np.zeros(0))

    def set_command(self, i: int, v_mps: float, omega_radps: float, t_s: float) -> None:
        """A fresh (v, omega) command for robot i arrived at time t_s."""
        self.cmd[i] = (v_mps, omega_radps)
        self.cmd_time_s[i] = t_s

    def plan(self, t_s: np.ndarray) -> None:
        """The coming physics steps, at times t_s (S,) [s]: the watchdog (no fresh command for
        watchdog_s stops the robot; trips counted) and the saturated (v, omega) of each."""
        p = self.p
        tripped = (t_s[:, None] - self.cmd_time_s) > p.watchdog_s            # (S, N)
        before = np.vstack([self._was_tripped[None, :], tripped])[:-1]
        self.trips += (tripped & ~before).sum(axis=0)
        if len(t_s):
            self._was_tripped = tripped[-1].copy()
        v_ref = np.where(tripped, 0.0, np.clip(self.cmd[:, 0], -p.v_max_mps, p.v_max_mps))
        w_ref = np.where(tripped, 0.0, np.clip(self.cmd[:, 1], -p.omega_max_radps, p.omega_max_radps))
        self.tripped = tripped
        self.ref_mps = np.stack([v_ref, w_ref], axis=2)                      # (S, N, 2)
        self._v_ref = v_ref[:, :, None]                                       # (S, N, 1)
        self._turn = w_ref * p.track_width_eff_m                              # (S, N)

    def control(self, k: int, counts: np.ndarray, wheel_speed_radps: np.ndarray) -> np.ndarray:
        """Physics step k of the plan: the PI loop on the encoder counts (N, 2) (integers, as
        int64 or float64), the motor on the true side wheel speed (N, 2) [rad/s], which only
        the motor model sees (back EMF), never the controller. Returns the torque (N, 2) [N m];
        ``duty``, ``duty_raw``, ``torque_nm`` and ``at_limit`` keep this step's values."""
        if self.prev_counts is None:
            self.prev_counts = counts
        raw = (counts - self.prev_counts) / self._speed_scale
        self.prev_counts = counts
        se = self.speed_est
        se += self._alpha2 * (raw - se)
        e_s = self._turn[k] - (se[:, 1] - se[:, 0])
        err = (self._v_ref[k] - se) + (self.p.k_turn * e_s)[:, None] * _TURN_SIGN
        step_err = err * self._dt2
        integral = self.integral + step_err
        duty_raw = self._kp * err + self._ki * integral
        over = np.abs(duty_raw) >= self._one
        # Conditional integration (anti-windup): stop integrating while the output is
        # saturated in the direction the error pushes, so the loop recovers without overshoot.
        # (Beyond +/-1, duty and error have the same sign exactly when their product is > 0.)
        saturated = over & (duty_raw * err > self._zero2)
        self.integral = np.where(saturated, self.integral, integral)
        duty = np.minimum(np.maximum(duty_raw, self._minus_one), self._one)
        tau = motor_torque(duty, wheel_speed_radps, self._stall, self._no_load)
        self.duty, self.duty_raw, self.torque_nm = duty, duty_raw, tau
        self.at_limit = over | (np.abs(tau) >= self._limit)
        return tau

    def step(self, t_s: float, counts: np.ndarray, wheel_speed_radps: np.ndarray) -> FirmwareOutput:
        """One firmware step at time t_s (a plan of one step and its control).

        counts: encoder counts (N, 2); wheel_speed_radps: true side wheel speed (N, 2), which
        only the motor model sees (back EMF), never the controller.
        """
        self.plan(np.array([t_s], dtype=float))
        tau = self.control(0, np.array(counts, copy=True), wheel_speed_radps)
        return FirmwareOutput(
            torque_nm=tau, duty=self.duty, at_limit=self.at_limit, speed_est_mps=self.speed_est.copy(),
            ref_mps=self.ref_mps[0], watchdog_tripped=self.tripped[0],
        )
