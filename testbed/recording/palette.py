"""The colours of a run's pictures, shared by the Rerun recording and summary.png: robot i has
the same colour in the viewer and in the figure, and so have the estimates, the plans, the
beacons and the robot pairs. Colours are 8-bit RGB; `mpl` gives matplotlib's 0-1 form.

numpy only: the summaries import this without Rerun, the recorder without matplotlib."""

from __future__ import annotations

import numpy as np

# matplotlib's tab10, so that a figure drawn with its default cycle would agree too.
ROBOTS = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189],
                   [140, 86, 75], [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207]], dtype=np.uint8)
# Robot pairs have colours of their own: a pair belongs to two robots, and mixing their colours
# gives look-alike browns.
PAIRS = np.array([[255, 215, 0], [0, 206, 209], [255, 105, 180], [173, 255, 47], [160, 82, 45],
                  [135, 206, 250], [255, 160, 122], [186, 85, 211], [154, 205, 50], [70, 130, 180]], dtype=np.uint8)
ESTIMATE = [255, 0, 255]          # a filter's estimate: the tracking target's, SLAM's path and beacons
PLANNED = [255, 200, 0]           # a planner's prediction and its path
DEAD_RECKONING = [150, 150, 150]  # SLAM's odometry-only path
OBSTACLE = [150, 150, 150]
BEACON = [255, 215, 0]            # SLAM's beacons (the posts)
REFERENCE = [255, 255, 255]       # a reference line: an expected value, rho
BAND = [150, 150, 150]            # the edges of a band of expected values
COVERAGE_ERROR = [230, 230, 230]
SATISFACTORY = [255, 200, 0]      # the coverage error counted as satisfactory
# The coverage levels: safety r, detection R, proximity R-hat.
LEVELS = {"r": [255, 255, 255], "R": [190, 190, 190], "R_hat": [120, 120, 120]}
BACKGROUND = [13, 13, 13]         # the viewer's, which summary.png takes too: the colours are chosen on it
# Obstacle lines of one robot: its colour, then darker and lighter, one per obstacle.
OBSTACLE_SHADES = (1.0, 0.55, 1.4, 0.35)


def robot_color(i: int) -> np.ndarray:
    """Robot i's colour (i: its index in the scenario's robots)."""
    return ROBOTS[i % len(ROBOTS)]


def pair_color(k: int) -> list[int]:
    """The line colour of the k-th robot pair."""
    return [int(v) for v in PAIRS[k % len(PAIRS)]]


def shade(c, f: float) -> list[int]:
    """A colour scaled towards black (f < 1) or towards white (f > 1)."""
    c = np.asarray(c, dtype=float)
    out = c * f if f <= 1 else c + (255 - c) * (f - 1)
    return [int(v) for v in np.clip(np.rint(out), 0, 255)]


def obstacle_line_color(robot_index: int, k_obstacle: int) -> list[int]:
    """The colour of robot `robot_index`'s distance to its k-th obstacle."""
    return shade(robot_color(robot_index), OBSTACLE_SHADES[k_obstacle % len(OBSTACLE_SHADES)])


def mpl(c) -> tuple[float, float, float]:
    """A colour as matplotlib takes it (0-1 floats)."""
    return tuple(int(v) / 255.0 for v in c[:3])
