"""The coverage grid: node coordinates, 2-D trapezoid weights and sensing windows.

Node ``(i, j)`` (row ``i``, column ``j``) sits at ``(x0 + s·j, y0 + s·i)`` metres, ``s`` the
spacing. The thesis grid is 160 × 160 nodes with ``s = 0.03125`` m from the origin (thesis §5.2 and
its DSP code), spanning ``[0, 4.96875]`` m on each axis. Integrals over the domain are the 2-D
trapezoid rule over the nodes: weight ``s² · c_i · c_j`` with ``c = ½`` on the first and last row
(column) and 1 inside, so the weights sum to the area the nodes span, ``(s·(n_cols−1)) ·
(s·(n_rows−1))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["Grid", "Window", "THESIS_GRID"]


class Window(NamedTuple):
    """A rectangular block of grid nodes, half-open: rows ``[row0, row1)``, columns ``[col0, col1)``."""

    row0: int
    row1: int
    col0: int
    col1: int

    @property
    def empty(self) -> bool:
        """True when the window holds no node (the footprint lies off the grid)."""
        return self.row0 >= self.row1 or self.col0 >= self.col1

    @property
    def index(self) -> tuple[slice, slice]:
        """``(rows, cols)`` slices, for ``array[window.index]``."""
        return slice(self.row0, self.row1), slice(self.col0, self.col1)

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the block (0 sized when empty)."""
        return max(0, self.row1 - self.row0), max(0, self.col1 - self.col0)


@dataclass(frozen=True)
class Grid:
    """A regular grid of nodes over a rectangle of the plane.

    Attributes:
        n_rows: number of node rows (along y), >= 2.
        n_cols: number of node columns (along x), >= 2.
        spacing_m: node spacing ``s``, metres, > 0.
        origin_m: ``(x0, y0)`` of node (0, 0), metres.

    Derived (read-only arrays): ``x_m`` ``(n_cols,)`` node x coordinates, ``y_m`` ``(n_rows,)`` node
    y coordinates, ``weights_m2`` ``(n_rows, n_cols)`` trapezoid weights in m², ``area_m2`` their sum.
    """

    n_rows: int = 160
    n_cols: int = 160
    spacing_m: float = 0.03125
    origin_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("n_rows", "n_cols"):
            value = getattr(self, name)
            if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool)
                    and value >= 2):
                raise ValueError(f"Grid: {name} must be an integer >= 2, got {value!r}")
        if not (isinstance(self.spacing_m, (int, float)) and math.isfinite(self.spacing_m)
                and self.spacing_m > 0):
            raise ValueError(f"Grid: spacing_m must be a finite number > 0, got {self.spacing_m!r}")
        origin = tuple(float(v) for v in self.origin_m)
        if len(origin) != 2 or not all(math.isfinite(v) for v in origin):
            raise ValueError(f"Grid: origin_m must be two finite numbers, got {self.origin_m!r}")
        object.__setattr__(self, "origin_m", origin)
        s = float(self.spacing_m)
        x = origin[0] + s * np.arange(self.n_cols)
        y = origin[1] + s * np.arange(self.n_rows)
        cx = np.ones(self.n_cols)
        cx[[0, -1]] = 0.5
        cy = np.ones(self.n_rows)
        cy[[0, -1]] = 0.5
        weights = s * s * np.outer(cy, cx)
        for arr in (x, y, weights):
            arr.setflags(write=False)
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "y_m", y)
        object.__setattr__(self, "weights_m2", weights)
        object.__setattr__(self, "area_m2", float(weights.sum()))

    x_m: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    y_m: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    weights_m2: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    area_m2: float = field(init=False, repr=False, compare=False)

    @property
    def shape(self) -> tuple[int, int]:
        """``(n_rows, n_cols)``."""
        return self.n_rows, self.n_cols

    def window(self, x_m: float, y_m: float, radius_m: float) -> Window:
        """The block of nodes that holds every node within ``radius_m`` of ``(x_m, y_m)``.

        One spare node is kept on each side against rounding; the block is clipped to the grid and
        may be empty (:attr:`Window.empty`) when the disc lies off the grid.
        """
        s = self.spacing_m
        x0, y0 = self.origin_m
        c0 = max(math.floor((x_m - radius_m - x0) / s), 0)
        c1 = min(math.ceil((x_m + radius_m - x0) / s) + 1, self.n_cols)
        r0 = max(math.floor((y_m - radius_m - y0) / s), 0)
        r1 = min(math.ceil((y_m + radius_m - y0) / s) + 1, self.n_rows)
        return Window(r0, r1, c0, c1)


#: The thesis grid: 160 × 160 nodes 0.03125 m apart from the origin.
THESIS_GRID = Grid()
