"""Wheel encoders and the z-gyro."""

from __future__ import annotations

import numpy as np


def encoder_counts(wheel_angle_rad: np.ndarray, wheel_radius_m: float, counts_per_m: np.ndarray) -> np.ndarray:
    """Quantised encoder counts (int64) for side wheel angles (N, 2): floor of the travel in counts."""
    return np.floor(wheel_angle_rad * wheel_radius_m * counts_per_m[:, None]).astype(np.int64)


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
