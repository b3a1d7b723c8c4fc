"""What a controller records during a tick: named scalars and 2-D shapes for the recording.

A controller writes through the ``Outputs`` it is handed (``out.scalar("cost", c)``); the host
(the agent, in-process or over UDP, or the SDK) sends the tick's items to the recorder in VALUES
datagrams (docs/protocol.md). Scalars become time series: plots under the robot in the Rerun
recording, summary figures in ``metrics.json`` (``robots.<id>.values.<name>``) and
``series.robots.<id>.<name>`` for ``expect:``. Points, line strips and grids are drawn in the
arena view under ``robots/<id>/values/<name>``.

Limits are the protocol's (one item fits one datagram); a call that breaks one raises at once,
in the controller's own frame, so the error names the user's line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..protocol.codec import MAX_VALUE_CELLS, MAX_VALUE_POINTS

NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")
MAX_POINTS = MAX_VALUE_POINTS    #: points in one points / line_strip item (one VALUES datagram)
MAX_GRID_CELLS = MAX_VALUE_CELLS  #: cells in one grid item (float32 on the wire)
MAX_ITEMS = 64                    #: items one tick may record
_F32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True, slots=True)
class Item:
    """One recorded value. kind: "scalar" (value: float), "points" / "line_strip" (value: (n, 2)
    float array [m]), "grid" (value: (rows, cols) float array; extent [x_min, x_max, y_min, y_max] [m],
    row 0 at y_min)."""

    kind: str
    name: str
    value: object
    extent: tuple[float, float, float, float] | None = None


class Outputs:
    """The tick's recorded items. ``scalars`` are the names the controller declared (its class's
    ``scalars``): only those may be recorded with ``scalar``, so a scenario's ``expect:`` can name
    them before anything runs."""

    __slots__ = ("scalars", "items", "_names")

    def __init__(self, scalars: tuple[str, ...] = ()) -> None:
        self.scalars = frozenset(scalars)
        self.items: list[Item] = []
        self._names: set[tuple[str, str]] = set()

    def scalar(self, name: str, value: float) -> None:
        """A value of the time series ``name`` at this tick (one per tick; a second replaces the first)."""
        if name not in self.scalars:
            raise ValueError(f"scalar {name!r} is not declared: add it to the controller class's "
                             f"`scalars` (declared: {sorted(self.scalars)})")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise TypeError(f"scalar {name!r}: expected a number, got {type(value).__name__} {value!r}") from None
        if not math.isfinite(v):
            # refused here, in the user's frame, rather than dropped later by the codec
            raise ValueError(f"scalar {name!r}: {v} is not finite")
        self._add(Item("scalar", name, v))

    def points(self, name: str, xy) -> None:
        """Points [[x, y], ...] [m] in the arena frame, drawn until the next call with this name."""
        self._add(Item("points", self._name(name), _xy(name, xy)))

    def line_strip(self, name: str, xy) -> None:
        """A polyline [[x, y], ...] [m] in the arena frame, drawn until the next call with this name."""
        self._add(Item("line_strip", self._name(name), _xy(name, xy)))

    def grid(self, name: str, values, extent: tuple[float, float, float, float]) -> None:
        """A scalar field on a grid (e.g. a density or cost map): values (rows, cols), row 0 at
        y_min, drawn as a heat map over ``extent`` = [x_min, x_max, y_min, y_max] [m]."""
        a = np.asarray(values, dtype=float)
        if a.ndim != 2 or a.size == 0:
            raise ValueError(f"grid {name!r}: expected a non-empty (rows, cols) array, got shape {a.shape}")
        if a.size > MAX_GRID_CELLS:
            raise ValueError(f"grid {name!r}: {a.shape[0]} x {a.shape[1]} cells, at most {MAX_GRID_CELLS}")
        if not np.isfinite(a).all() or np.abs(a).max() > _F32_MAX:
            raise ValueError(f"grid {name!r}: values must be finite and within float32 range (|v| <= {_F32_MAX:.4g})")
        ext = tuple(float(v) for v in extent)
        if len(ext) != 4 or not all(math.isfinite(v) for v in ext) or not (ext[0] < ext[1] and ext[2] < ext[3]):
            raise ValueError(f"grid {name!r}: extent must be finite [x_min, x_max, y_min, y_max] with min < max, got {extent!r}")
        self._add(Item("grid", self._name(name), a, ext))

    def clear(self) -> list[Item]:
        """The items recorded since the last clear (the host calls this once per tick)."""
        items, self.items = self.items, []
        self._names = set()
        return items

    def _name(self, name: str) -> str:
        if not isinstance(name, str) or not NAME.fullmatch(name):
            raise ValueError(f"value name {name!r}: a letter, then letters, digits or '_', at most 32")
        return name

    def _add(self, item: Item) -> None:
        key = (item.kind, item.name)
        if key in self._names:
            self.items = [i for i in self.items if (i.kind, i.name) != key]
        elif len(self.items) >= MAX_ITEMS:
            raise ValueError(f"at most {MAX_ITEMS} values per tick")
        self._names.add(key)
        self.items.append(item)


def _xy(name: str, xy) -> np.ndarray:
    a = np.asarray(xy, dtype=float)
    if a.size == 0:
        a = a.reshape(0, 2)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name!r}: expected [[x, y], ...], got shape {a.shape}")
    if len(a) > MAX_POINTS:
        raise ValueError(f"{name!r}: {len(a)} points, at most {MAX_POINTS}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name!r}: points must be finite")
    return a
