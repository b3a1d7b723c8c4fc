"""Cumulative coverage maps (T 11), the coverage error and the coverage gradient (T 13).

A map holds ``Q``, an ``(n_rows, n_cols)`` array of coverage (sensing rate × seconds) on the nodes
of a :class:`~testbed.coverage.grid.Grid`, integrated in time with the trapezoid rule and capped at
the desired coverage ``C*``::

    Q ← min(Q + ½ (S_prev + S) Δt, C*),

``S_prev`` the sensing at the robot's previous position and ``S`` at its current one.

Fast path: a robot's sensing is zero beyond its sensing radius, so :class:`SensingTrace` evaluates
it only on the window of nodes around the robot (:class:`Footprint`) and keeps the previous
footprint; :meth:`CoverageMap.add` touches only the previous and the current windows, and
:func:`coverage_gradient` sums only over the current window. The ``*_full`` functions are the
whole-grid reference the tests hold the fast path to.

Maps: each robot keeps its own (its own sensing, and the maximum of its peers' maps when they are
within proximity, :meth:`CoverageMap.merge_max`); :class:`GlobalCoverage` accumulates everyone's
sensing into one map, the one the coverage error and the figures use.

Coverage error (the thesis code, normalised)::

    e = ∬ max(0, C* − Q)³ φ dx̃ / (C*³ ∬ φ dx̃),

1 on an empty map and 0 on a full one (``φ ≡ 1`` by default). The thesis code divided by
``C*³ · 5²`` though its nodes span 4.96875 m, so its empty-map error was 0.9877; here the divisor is
the trapezoid area of the grid itself.

Coverage gradient (T 13), ``h'(w) = 3 max(0, w)²``::

    a_i = 2 ∬ h'(C* − Q_i) S_i'(p_i) (x_i − x̃) φ(x̃) dx̃,

which is the gradient w.r.t. ``x_i``, at fixed ``Q_i``, of the coverage rate
``ρ_i = ∬ h'(C* − Q_i) S_i(p_i) φ dx̃`` (:func:`coverage_rate_full`): while no node is capped,
``ρ_i = −d/dt ∬ h(C* − Q) φ dx̃`` for robot ``i``'s sensing alone, so moving along ``a_i`` makes the
(unnormalised) error fall fastest. Units: coverage³ per second per metre.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .grid import Grid, Window
from .params import SensingParams
from .sensing import sensing

__all__ = [
    "Footprint",
    "Increment",
    "SensingTrace",
    "CoverageMap",
    "GlobalCoverage",
    "footprint",
    "sensing_full",
    "update_full",
    "coverage_error",
    "coverage_gradient",
    "coverage_gradient_full",
    "coverage_rate_full",
]


class Footprint(NamedTuple):
    """One robot's sensing on the window of nodes around it.

    Attributes:
        window: the block of nodes (may be empty when the robot is off the grid).
        position_m: ``(x, y)`` of the robot, metres.
        sensing: ``window.shape`` array of ``S_i(p)``, coverage units per second.
        gap: ``window.shape`` array of ``max(0, R_i² − p)``, m² (``S_i' = −2 M/R⁴ · gap``).
        dx_m: ``(cols,)`` ``x_i − x̃`` for the window's columns, metres.
        dy_m: ``(rows,)`` ``y_i − ỹ`` for the window's rows, metres.
        slope: ``−2 M_i / R_i⁴``, so that ``S_i'(p) = slope · gap``.
    """

    window: Window
    position_m: tuple[float, float]
    sensing: NDArray[np.float64]
    gap: NDArray[np.float64]
    dx_m: NDArray[np.float64]
    dy_m: NDArray[np.float64]
    slope: float


class Increment(NamedTuple):
    """The trapezoid increment ``½ (S_prev + S) Δt`` as two windowed pieces.

    ``previous`` may be ``None`` (no earlier sensing: counted as zero). ``dt_s`` in seconds.
    """

    previous: Footprint | None
    current: Footprint
    dt_s: float


def _position(name: str, position: ArrayLike) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in np.asarray(position, dtype=float).reshape(-1))
    except (TypeError, ValueError):
        raise ValueError(f"{name}: position must be two numbers (x, y) in metres, got {position!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name}: position must be finite, got {position!r}")
    return x, y


def footprint(grid: Grid, position_m: ArrayLike, params: SensingParams) -> Footprint:
    """The sensing of a robot at ``position_m`` (``(2,)``, metres) on its window of ``grid``."""
    x, y = _position("footprint", position_m)
    radius = params.radius_m
    win = grid.window(x, y, radius)
    if win.empty:
        win = Window(0, 0, 0, 0)
    dx = x - grid.x_m[win.col0:win.col1]
    dy = y - grid.y_m[win.row0:win.row1]
    gap = np.add.outer(dy * dy, dx * dx)
    np.subtract(radius * radius, gap, out=gap)
    np.maximum(gap, 0.0, out=gap)
    sens = gap * gap
    coef = params.peak / radius ** 4
    sens *= coef
    return Footprint(win, (x, y), sens, gap, dx, dy, -2.0 * coef)


class SensingTrace:
    """One robot's sensing over time: remembers the previous footprint for the time trapezoid.

    Args:
        grid: the coverage grid.
        params: the robot's sensing function.
        position_m: optional ``(x, y)``, metres: the pose the robot is sensing at now. Without it
            the first :meth:`advance` counts the earlier sensing as zero (as the thesis code, whose
            ``S`` starts at 0).
    """

    def __init__(self, grid: Grid, params: SensingParams, position_m: ArrayLike | None = None):
        if not isinstance(grid, Grid):
            raise ValueError(f"SensingTrace: grid must be a Grid, got {type(grid).__name__}")
        if not isinstance(params, SensingParams):
            raise ValueError(f"SensingTrace: params must be SensingParams, got {type(params).__name__}")
        self.grid = grid
        self.params = params
        self.previous: Footprint | None = None
        if position_m is not None:
            self.reset(position_m)

    def reset(self, position_m: ArrayLike | None = None) -> None:
        """Forget the past; with ``position_m`` the robot is taken to be sensing there now."""
        self.previous = None if position_m is None else footprint(self.grid, position_m, self.params)

    def advance(self, position_m: ArrayLike, dt_s: float) -> Increment:
        """Move to ``position_m`` after ``dt_s`` seconds (>= 0); returns the map increment."""
        if not (isinstance(dt_s, (int, float, np.floating)) and math.isfinite(dt_s) and dt_s >= 0):
            raise ValueError(f"SensingTrace.advance: dt_s must be a finite number >= 0, got {dt_s!r}")
        current = footprint(self.grid, position_m, self.params)
        inc = Increment(self.previous, current, float(dt_s))
        self.previous = current
        return inc


class CoverageMap:
    """A cumulative coverage map ``Q`` on ``grid``, capped at ``c_star``.

    Args:
        grid: the coverage grid.
        c_star: ``C* > 0``, coverage units.
        values: optional initial ``(n_rows, n_cols)`` coverage in ``[0, C*]`` (copied); zeros by
            default.

    Attributes:
        values: the ``(n_rows, n_cols)`` coverage array (updated in place).
    """

    def __init__(self, grid: Grid, c_star: float, values: ArrayLike | None = None):
        if not isinstance(grid, Grid):
            raise ValueError(f"CoverageMap: grid must be a Grid, got {type(grid).__name__}")
        if not (isinstance(c_star, (int, float)) and math.isfinite(c_star) and c_star > 0):
            raise ValueError(f"CoverageMap: c_star must be a finite number > 0, got {c_star!r}")
        self.grid = grid
        self.c_star = float(c_star)
        if values is None:
            self.values = np.zeros(grid.shape)
        else:
            arr = np.array(values, dtype=float)
            if arr.shape != grid.shape:
                raise ValueError(f"CoverageMap: values must have shape {grid.shape}, got {arr.shape}")
            if not (np.all(arr >= 0) and np.all(arr <= self.c_star)):
                raise ValueError(f"CoverageMap: values must lie in [0, c_star={self.c_star}]")
            self.values = arr

    def copy(self) -> "CoverageMap":
        """An independent copy."""
        return CoverageMap(self.grid, self.c_star, self.values)

    def add(self, increment: Increment) -> None:
        """``Q ← min(Q + ½ (S_prev + S) Δt, C*)`` on the previous and current windows only."""
        half_dt = 0.5 * increment.dt_s
        c_star = self.c_star
        q = self.values
        prev = increment.previous
        cur = increment.current
        if prev is not None and not prev.window.empty:
            view = q[prev.window.index]
            view += half_dt * prev.sensing
        if not cur.window.empty:
            view = q[cur.window.index]
            view += half_dt * cur.sensing
            np.minimum(view, c_star, out=view)
        if prev is not None and not prev.window.empty:
            view = q[prev.window.index]
            np.minimum(view, c_star, out=view)

    def merge_max(self, other: "CoverageMap") -> None:
        """Cell-wise maximum with ``other`` (same grid and ``C*``), in place; ``other`` is unchanged."""
        if not isinstance(other, CoverageMap):
            raise ValueError(f"CoverageMap.merge_max: other must be a CoverageMap, got {type(other).__name__}")
        if other.grid != self.grid or other.c_star != self.c_star:
            raise ValueError(
                "CoverageMap.merge_max: maps differ in grid or c_star "
                f"({self.grid}, {self.c_star}) vs ({other.grid}, {other.c_star})"
            )
        np.maximum(self.values, other.values, out=self.values)

    def levels_u8(self) -> NDArray[np.uint8]:
        """The map quantised to 8 bits (0 = empty, 255 = C*), for pictures and the wire: a 160 x 160
        map is 25.6 kB, and 1/255 of C* is far below what a heat map shows."""
        return np.clip(np.rint(self.values * (255.0 / self.c_star)), 0, 255).astype(np.uint8)

    def error(self, preference: ArrayLike | None = None) -> float:
        """The normalised coverage error of this map, see :func:`coverage_error`."""
        return coverage_error(self.values, self.grid, self.c_star, preference)

    def gradient(self, fp: Footprint, preference: ArrayLike | None = None) -> NDArray[np.float64]:
        """The coverage gradient ``a_i`` (T 13) of the robot at ``fp`` on this map, ``(2,)``."""
        return coverage_gradient(self.values, fp, self.grid, self.c_star, preference)


class GlobalCoverage:
    """Everyone's sensing accumulated into one map (the map of the coverage error and figures).

    Args:
        grid: the coverage grid.
        c_star: ``C*``, coverage units.
        sensing: robot id → its :class:`SensingParams`.
    """

    def __init__(self, grid: Grid, c_star: float, sensing: Mapping[Hashable, SensingParams]):
        self.map = CoverageMap(grid, c_star)
        self.traces = {rid: SensingTrace(grid, params) for rid, params in dict(sensing).items()}

    def advance(self, positions_m: Mapping[Hashable, ArrayLike], dt_s: float) -> list[Window]:
        """Every robot moves to its ``(x, y)`` in ``positions_m`` (all ids, metres) after ``dt_s``;
        returns the windows of the map that changed."""
        missing = set(self.traces) - set(positions_m)
        extra = set(positions_m) - set(self.traces)
        if missing or extra:
            raise ValueError(
                f"GlobalCoverage.advance: positions must name exactly the robots {sorted(map(str, self.traces))}; "
                f"missing {sorted(map(str, missing))}, unknown {sorted(map(str, extra))}"
            )
        changed = []
        for rid, trace in self.traces.items():
            inc = trace.advance(positions_m[rid], dt_s)
            self.map.add(inc)
            changed.append(inc.current.window)
            if inc.previous is not None:
                changed.append(inc.previous.window)
        return changed

    def error(self, preference: ArrayLike | None = None) -> float:
        """The normalised coverage error of the global map."""
        return self.map.error(preference)


def _preference(grid: Grid, preference: ArrayLike | None) -> NDArray[np.float64] | None:
    if preference is None:
        return None
    phi = np.asarray(preference, dtype=float)
    if phi.shape != grid.shape:
        raise ValueError(f"coverage: preference must have shape {grid.shape}, got {phi.shape}")
    if not np.all(phi >= 0):
        raise ValueError("coverage: preference must be >= 0 everywhere")
    return phi


def sensing_full(grid: Grid, position_m: ArrayLike, params: SensingParams) -> NDArray[np.float64]:
    """Reference: ``S_i`` on every node, ``(n_rows, n_cols)``, coverage units per second."""
    x, y = _position("sensing_full", position_m)
    p = (x - grid.x_m[None, :]) ** 2 + (y - grid.y_m[:, None]) ** 2
    return sensing(p, params)


def update_full(
    values: ArrayLike, sensing_prev: ArrayLike, sensing_now: ArrayLike, dt_s: float, c_star: float
) -> NDArray[np.float64]:
    """Reference: ``min(Q + ½ (S_prev + S) Δt, C*)`` on the whole grid (a new array)."""
    return np.minimum(np.asarray(values) + 0.5 * (np.asarray(sensing_prev) + sensing_now) * dt_s, c_star)


def coverage_error(
    values: ArrayLike, grid: Grid, c_star: float, preference: ArrayLike | None = None,
    area_m2: float | None = None,
) -> float:
    """``e = ∬ max(0, C* − Q)³ φ / (C*³ ∬ φ)``, 2-D trapezoid; 1 when empty, 0 when full.

    Args:
        values: ``(n_rows, n_cols)`` coverage ``Q``.
        grid: its grid.
        c_star: ``C* > 0``.
        preference: optional ``(n_rows, n_cols)`` ``φ >= 0``, not all zero.
        area_m2: optional: divide by ``C*³ · area_m2`` instead of ``C*³ ∬ φ``. The thesis DSP code
            divides by ``C³ · size²`` (25 m²) while its trapezoid spans the nodes (4.96875 m a
            side): its empty map is at ``e = 0.9875``.
    """
    q = np.asarray(values, dtype=float)
    if q.shape != grid.shape:
        raise ValueError(f"coverage_error: values must have shape {grid.shape}, got {q.shape}")
    if not (math.isfinite(c_star) and c_star > 0):
        raise ValueError(f"coverage_error: c_star must be finite and > 0, got {c_star!r}")
    phi = _preference(grid, preference)
    w = grid.weights_m2 if phi is None else grid.weights_m2 * phi
    norm = float(w.sum())
    if norm == 0.0:
        raise ValueError("coverage_error: preference is zero everywhere")
    if area_m2 is not None:
        if not (math.isfinite(area_m2) and area_m2 > 0):
            raise ValueError(f"coverage_error: area_m2 must be finite and > 0, got {area_m2!r}")
        norm = float(area_m2)
    return coverage_errors(q, c_star, [(w, norm)])[0]


def coverage_errors(values: NDArray[np.float64], c_star: float,
                    weightings: list[tuple[NDArray[np.float64], float]]) -> list[float]:
    """:func:`coverage_error` of one map under several weightings ``(w, norm)`` (``w`` the
    trapezoid weights times φ, ``norm`` what the sum is divided by before ``C*³``), the cube shared
    and nothing validated: for a monitor that checked its weightings once and calls this every tick."""
    return WindowedErrors(values, c_star, weightings).errors()


class WindowedErrors:
    """:func:`coverage_errors` of a map that changes in windows, kept up to date per window: the
    weighted cubes are held per node and recomputed only where the map changed, so each error
    costs one sum; the same element-wise operations and the same sum as ``coverage_errors``, so
    the same bits.

    Args:
        values: the map ``Q`` as it is now (``(n_rows, n_cols)``).
        c_star: ``C* > 0``.
        weightings: as for :func:`coverage_errors`.
    """

    def __init__(self, values: NDArray[np.float64], c_star: float, weightings: list[tuple[NDArray[np.float64], float]]):
        self.c_star = float(c_star)
        self.weightings = weightings
        g3 = self._gap_cubed(values)
        self.terms = [w * g3 for w, _ in weightings]

    def _gap_cubed(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.maximum(0.0, self.c_star - q) ** 3

    def update(self, values: NDArray[np.float64], windows: list[Window]) -> None:
        """The map changed only inside ``windows``: recompute the terms there."""
        for win in windows:
            if win.empty:
                continue
            idx = win.index
            g3 = self._gap_cubed(values[idx])
            for t, (w, _) in zip(self.terms, self.weightings):
                t[idx] = w[idx] * g3

    def errors(self) -> list[float]:
        return [float(np.sum(t) / (self.c_star ** 3 * norm)) for t, (_, norm) in zip(self.terms, self.weightings)]


def coverage_gradient(
    values: NDArray[np.float64],
    fp: Footprint,
    grid: Grid,
    c_star: float,
    preference: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """``a_i`` (T 13) from the robot's footprint ``fp`` and its map ``values``, ``(2,)``.

    Sums only over ``fp.window``, with the trapezoid weights of those nodes in the whole grid.
    """
    win = fp.window
    if win.empty:
        return np.zeros(2)
    index = win.index
    gap_q = c_star - values[index]
    np.maximum(gap_q, 0.0, out=gap_q)
    g = gap_q * gap_q
    g *= fp.gap
    g *= grid.weights_m2[index]
    if preference is not None:
        g *= np.asarray(preference)[index]
    # 2 · h' · S' = 2 · 3 gap_q² · slope · gap
    scale = 6.0 * fp.slope
    return np.array([scale * (g.sum(axis=0) @ fp.dx_m), scale * (g.sum(axis=1) @ fp.dy_m)])


def coverage_gradient_full(
    values: ArrayLike,
    grid: Grid,
    position_m: ArrayLike,
    params: SensingParams,
    c_star: float,
    preference: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Reference: ``a_i`` (T 13) summed over the whole grid, ``(2,)``."""
    x, y = _position("coverage_gradient_full", position_m)
    phi = _preference(grid, preference)
    dx = x - grid.x_m[None, :]
    dy = y - grid.y_m[:, None]
    p = dx ** 2 + dy ** 2
    dsens = -2.0 * params.peak / params.radius_m ** 4 * np.maximum(0.0, params.radius_m ** 2 - p)
    h1 = 3.0 * np.maximum(0.0, c_star - np.asarray(values, dtype=float)) ** 2
    f = 2.0 * h1 * dsens * grid.weights_m2 * (1.0 if phi is None else phi)
    return np.array([np.sum(f * dx), np.sum(f * dy)])


def coverage_rate_full(
    values: ArrayLike,
    grid: Grid,
    position_m: ArrayLike,
    params: SensingParams,
    c_star: float,
    preference: ArrayLike | None = None,
) -> float:
    """``ρ_i = ∬ h'(C* − Q) S_i(p_i) φ dx̃``: the objective ``a_i`` is the ``x_i``-gradient of.

    Coverage³ per second; at fixed ``Q`` its gradient in ``x_i`` is :func:`coverage_gradient_full`.
    """
    phi = _preference(grid, preference)
    h1 = 3.0 * np.maximum(0.0, c_star - np.asarray(values, dtype=float)) ** 2
    s = sensing_full(grid, position_m, params)
    return float(np.sum(h1 * s * grid.weights_m2 * (1.0 if phi is None else phi)))
