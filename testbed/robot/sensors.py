"""Wheel encoders and the z-gyro."""

from __future__ import annotations

import numpy as np
from numba import njit


def encoder_counts(wheel_angle_rad: np.ndarray, wheel_radius_m: float, counts_per_m: np.ndarray) -> np.ndarray:
    """Quantised encoder counts (int64) for side wheel angles (N, 2): floor of the travel in counts."""
    return encoder_counts_f(wheel_angle_rad, wheel_radius_m, counts_per_m[:, None]).astype(np.int64)


@njit(cache=True)
def encoder_counts_f(wheel_angle_rad: np.ndarray, wheel_radius_m: float, counts_per_m: np.ndarray) -> np.ndarray:
    """The same counts as whole float64 numbers (exact below 2**53), for the firmware's loop at
    physics rate, which only takes their differences (compiled: it calls this per robot and side
    with floats; arrays broadcast, counts_per_m against the angles)."""
    return np.floor(wheel_angle_rad * wheel_radius_m * counts_per_m)


class Gyro:
    """Z-axis rate gyros of N robots: truth + bias + white noise; the bias is a random walk.

    The per-sample white-noise sigma is density * sqrt(rate), so the noise on a rate averaged
    over any window is independent of the sample rate, as for a real band-limited sensor.
    """

    def __init__(self, bias_radps: np.ndarray, noise_density: np.ndarray, bias_walk: np.ndarray,
                 dt_s: float, rng: np.random.Generator):
        self.bias = np.array(bias_radps, dtype=float)
        self.sigma = np.asarray(noise_density, dtype=float) / np.sqrt(dt_s)
        self.walk = np.asarray(bias_walk, dtype=float) * np.sqrt(dt_s)
        self.rng = rng

    def sample(self, true_rate_radps: np.ndarray) -> np.ndarray:
        """One sample per robot (N,) [rad/s]; advances the bias walk by one step."""
        n = self.bias.shape[0]
        noise = self.rng.standard_normal((2, n))
        self.bias += self.walk * noise[0]
        return true_rate_radps + self.bias + self.sigma * noise[1]

    def sample_block(self, true_rate_radps: np.ndarray) -> np.ndarray:
        """S consecutive samples per robot (S, N) [rad/s] for true rates (S, N): the same
        numbers as S calls of ``sample`` (one draw of the generator, the bias walk summed in
        the same order), in a handful of array operations instead of S times as many."""
        s, n = true_rate_radps.shape
        noise = self.rng.standard_normal((s, 2, n))
        steps = np.vstack([self.bias[None, :], self.walk * noise[:, 0, :]])
        bias = np.cumsum(steps, axis=0)[1:]  # sequential sums: bias_k = bias_(k-1) + walk n_k
        if s:
            self.bias = bias[-1].copy()
        return true_rate_radps + bias + self.sigma * noise[:, 1, :]
