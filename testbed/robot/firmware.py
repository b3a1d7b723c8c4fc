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

from numba import njit

from .motor import motor_torque
from .sensors import encoder_counts_f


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


# The per-step loop is compiled (numba): per physics step it is a handful of floating-point
# operations per robot, and as numpy array calls it and the encoders cost 36 us a step whatever
# the robot count (the calls, not the arithmetic), a fifth of a 3-robot step; compiled, about
# 1 us. The operations are the array code's, in the same order (no fast-math), so the numbers
# are too. cache=True keeps the machine code beside this file: only the first run on a machine
# compiles. Compiled code does not check bounds: ``Firmware.control`` checks its arguments.

# The constants' and the state's last axis, per robot and side.
_CPM, _SCALE, _ALPHA, _KP, _KI, _STALL, _LIMIT, _NO_LOAD, _K_TURN = range(9)
_PREV, _EST, _INTEGRAL = range(3)
_TAU, _DUTY, _DUTY_RAW = range(3)


@njit(cache=True)
def _control_step(k, angles, speeds, wheel_radius_m, dt_s, c, s, turn, v_ref, out, at_limit, first):
    """Physics step k for every robot: encoders, the speed filter, the PI loop with its
    turn coupling and conditional integration, the motor. Writes out[..., _TAU/_DUTY/_DUTY_RAW],
    at_limit[k] and the state s in place."""
    for i in range(angles.shape[0]):
        for j in range(2):
            counts = encoder_counts_f(angles[i, j], wheel_radius_m, c[i, j, _CPM])
            if first:
                s[i, j, _PREV] = counts
            raw = (counts - s[i, j, _PREV]) / c[i, j, _SCALE]
            s[i, j, _PREV] = counts
            s[i, j, _EST] += c[i, j, _ALPHA] * (raw - s[i, j, _EST])
        coupling = c[i, 0, _K_TURN] * (turn[k, i] - (s[i, 1, _EST] - s[i, 0, _EST]))
        for j in range(2):
            # e_L = v - v_L - k e_s, e_R = v - v_R + k e_s
            err = (v_ref[k, i] - s[i, j, _EST]) + coupling * (-1.0 if j == 0 else 1.0)
            integral = s[i, j, _INTEGRAL] + err * dt_s
            duty_raw = c[i, j, _KP] * err + c[i, j, _KI] * integral
            over = abs(duty_raw) >= 1.0
            # Conditional integration (anti-windup): stop integrating while the output is
            # saturated in the direction the error pushes, so the loop recovers without
            # overshoot. (Beyond +/-1, duty and error have the same sign exactly when their
            # product is > 0.)
            if not (over and duty_raw * err > 0.0):
                s[i, j, _INTEGRAL] = integral
            duty = min(max(duty_raw, -1.0), 1.0)
            tau = motor_torque(duty, speeds[i, j], c[i, j, _STALL], c[i, j, _NO_LOAD])
            out[i, j, _TAU], out[i, j, _DUTY], out[i, j, _DUTY_RAW] = tau, duty, duty_raw
            at_limit[k, i, j] = over or abs(tau) >= c[i, j, _LIMIT]


class Firmware:
    """Firmware of N robots. State is explicit and all of it lives here.

    A control tick is ``plan(t_s)`` with the times of its physics steps (commands only change
    between ticks, so the watchdog and the saturated references of every step are known at
    its start), then ``control(k, wheel_angle, wheel_speed)`` once per physics step k: the
    firmware reads its encoders from the true side wheel angles (quantised as a real encoder
    is), and runs the loop for all N robots in one compiled call. ``step`` is one plan and one
    control, for callers that step the firmware alone.
    """

    def __init__(self, params: FirmwareParams, wheel_radius_m: float, dt_s: float):
        self.p = params
        self.r = float(wheel_radius_m)
        self.dt = float(dt_s)
        n = params.kp.shape[0]
        self.n = n
        self.cmd = np.zeros((n, 2))               # (v_mps, omega_radps) as received
        self.cmd_time_s = np.full(n, -np.inf)     # when the last fresh command arrived
        self.trips = np.zeros(n, dtype=int)       # how often the watchdog stopped each robot
        self._was_tripped = np.ones(n, dtype=bool)
        # Filter coefficient of the discrete first-order low-pass.
        alpha = self.dt / (params.speed_filter_tau_s + self.dt)
        const = np.zeros((n, 2, 9))
        for axis, value in ((_CPM, params.counts_per_m), (_SCALE, params.counts_per_m * self.dt),  # counts per step at 1 m/s
                            (_ALPHA, alpha), (_KP, params.kp), (_KI, params.ki), (_STALL, params.stall_torque_nm),
                            (_LIMIT, params.stall_torque_nm * (1 - 1e-9)), (_NO_LOAD, params.no_load_speed_radps),
                            (_K_TURN, params.k_turn)):
            const[:, :, axis] = np.asarray(value, dtype=float)[:, None]
        self._const = const
        self._state = np.zeros((n, 2, 3))         # encoder counts last step, speed estimate, integral
        self._out = np.zeros((n, 2, 3))           # torque, duty, raw duty of the last step
        self._primed = False                      # the first step has no previous counts
        self.plan(np.zeros(0))
        # The kernel's first call in a process loads its machine code (a third of a second):
        # here, in the run's set-up (while the agents start), not in its first tick. On
        # scratch arrays in the layout the simulator passes (views of one array per tick).
        scratch = np.zeros((n, 4))
        _control_step(0, scratch[:, :2], scratch[:, 2:], self.r, self.dt, const, np.zeros((n, 2, 3)), np.zeros((1, n)),
                      np.zeros((1, n)), np.zeros((n, 2, 3)), np.zeros((1, n, 2), dtype=bool), True)

    @property
    def speed_est(self) -> np.ndarray:
        """(N, 2) the firmware's own (filtered encoder) wheel-speed estimate [m/s]."""
        return self._state[:, :, _EST]

    @property
    def integral(self) -> np.ndarray:
        """(N, 2) the PI loop's integral of the speed error [m]."""
        return self._state[:, :, _INTEGRAL]

    @property
    def torque_nm(self) -> np.ndarray:
        """(N, 2) the motor torque of the last step [N m]."""
        return self._out[:, :, _TAU]

    @property
    def duty(self) -> np.ndarray:
        """(N, 2) the duty of the last step, in [-1, 1]."""
        return self._out[:, :, _DUTY]

    @property
    def duty_raw(self) -> np.ndarray:
        """(N, 2) the PI output of the last step before saturation."""
        return self._out[:, :, _DUTY_RAW]

    @property
    def at_limit(self) -> np.ndarray:
        """(N, 2) bool: in the last step the duty saturated or the current limit clipped the torque."""
        return self.at_limit_steps[self._last]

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
        self._v_ref = np.ascontiguousarray(v_ref)                             # (S, N)
        self._turn = w_ref * p.track_width_eff_m                              # (S, N)
        #: (S, N, 2) bool: per planned step, duty saturated or torque clipped by the current limit
        self.at_limit_steps = np.zeros((max(len(t_s), 1), self.n, 2), dtype=bool)
        self._last = 0

    def control(self, k: int, wheel_angle_rad: np.ndarray, wheel_speed_radps: np.ndarray) -> np.ndarray:
        """Physics step k of the plan: the encoders read from the true side wheel angles (N, 2)
        [rad], the PI loop on their counts, the motor on the true side wheel speed (N, 2)
        [rad/s], which only the motor model sees (back EMF), never the controller. Returns the
        torque (N, 2) [N m]; ``duty``, ``duty_raw``, ``torque_nm`` and ``at_limit`` keep this
        step's values."""
        if not 0 <= k < self._turn.shape[0]:
            raise IndexError(f"Firmware.control: step {k} is not in the plan's {self._turn.shape[0]} steps")
        if wheel_angle_rad.shape != (self.n, 2) or wheel_speed_radps.shape != (self.n, 2):
            raise ValueError(f"Firmware.control: wheel angles and speeds must be ({self.n}, 2) float arrays, "
                             f"got {wheel_angle_rad.shape} and {wheel_speed_radps.shape}")
        _control_step(k, wheel_angle_rad, wheel_speed_radps, self.r, self.dt, self._const, self._state, self._turn,
                      self._v_ref, self._out, self.at_limit_steps, not self._primed)
        self._primed, self._last = True, k
        return self.torque_nm

    def step(self, t_s: float, wheel_angle_rad: np.ndarray, wheel_speed_radps: np.ndarray) -> FirmwareOutput:
        """One firmware step at time t_s (a plan of one step and its control).

        wheel_angle_rad: true side wheel angles (N, 2), read through the encoders;
        wheel_speed_radps: true side wheel speed (N, 2), which only the motor model sees (back
        EMF), never the controller.
        """
        self.plan(np.array([t_s], dtype=float))
        tau = self.control(0, np.asarray(wheel_angle_rad, dtype=float), np.asarray(wheel_speed_radps, dtype=float))
        return FirmwareOutput(
            torque_nm=tau.copy(), duty=self.duty.copy(), at_limit=self.at_limit.copy(), speed_est_mps=self.speed_est.copy(),
            ref_mps=self.ref_mps[0], watchdog_tripped=self.tripped[0],
        )
