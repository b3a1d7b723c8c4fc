"""Helper functions a Robotarium script would take from `rps.utilities`, written here for the
tests (the Robotarium's own package is not a dependency): a unicycle go-to-point controller,
the single-integrator to unicycle map, an at-position check."""

import numpy as np


def uni_position_controller(x, goals, gain=1.0, angular_gain=3.0, v_max=0.15):
    """(2, N) [v; omega] driving unicycles at poses x (3, N) toward goals (2, N)."""
    d = goals - x[:2]
    dist = np.hypot(d[0], d[1])
    heading_error = np.arctan2(d[1], d[0]) - x[2]
    heading_error = np.arctan2(np.sin(heading_error), np.cos(heading_error))
    v = np.minimum(gain * dist, v_max) * np.cos(heading_error)
    return np.vstack([v, angular_gain * heading_error])


def si_to_uni(dxi, x, projection_m=0.05):
    """Single-integrator velocities (2, N) of a point projection_m ahead of each robot, as unicycle
    velocities (the near-identity diffeomorphism)."""
    c, s = np.cos(x[2]), np.sin(x[2])
    return np.vstack([c * dxi[0] + s * dxi[1], (-s * dxi[0] + c * dxi[1]) / projection_m])


def at_positions(x, goals, tolerance_m=0.05):
    return bool(np.all(np.hypot(*(x[:2] - goals)) < tolerance_m))
