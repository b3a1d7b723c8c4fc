"""A tick's recorded values (``Outputs`` items) as VALUES datagrams and back (docs/protocol.md 4.17).

Every host of a controller uses this: the agent, in-process or over UDP, and the SDK for
programs outside the run; the recorder turns the datagrams back into items.
"""

from __future__ import annotations

import numpy as np

from ..protocol.codec import HEADER_SIZE, MAX_VALUES_BYTES, ValueKind, ValuesMsg
from .outputs import Item

_KINDS = {"scalar": ValueKind.SCALAR, "points": ValueKind.POINTS, "line_strip": ValueKind.LINE_STRIP,
          "grid": ValueKind.GRID}
_NAMES = {v: k for k, v in _KINDS.items()}
_FIXED = ValuesMsg._S.size - HEADER_SIZE


def wire_item(item: Item) -> tuple:
    """An Outputs item as a VALUES item (kind, name, payload)."""
    kind = _KINDS[item.kind]
    if kind == ValueKind.SCALAR:
        return (kind, item.name, float(item.value))
    a = np.asarray(item.value, dtype=float)
    if kind == ValueKind.GRID:
        return (kind, item.name, (a.shape[0], a.shape[1], item.extent, tuple(a.ravel().tolist())))
    return (kind, item.name, tuple(map(tuple, a.tolist())))


def _size(w: tuple) -> int:
    kind, name, payload = w
    n = 2 + len(name)
    if kind == ValueKind.SCALAR:
        return n + 8
    if kind == ValueKind.GRID:
        return n + 36 + 4 * len(payload[3])
    return n + 2 + 16 * len(payload)


def values_messages(robot_index: int, tick: int, time_s: float, items: list[Item]) -> list[ValuesMsg]:
    """The VALUES datagrams carrying ``items`` (as few as fit, in order)."""
    out, batch, size = [], [], _FIXED
    for w in map(wire_item, items):
        n = _size(w)
        if batch and size + n > MAX_VALUES_BYTES:
            out.append(ValuesMsg(robot_index, tick, time_s, tuple(batch)))
            batch, size = [], _FIXED
        batch.append(w)
        size += n
    if batch:
        out.append(ValuesMsg(robot_index, tick, time_s, tuple(batch)))
    return out


def items_of(msg: ValuesMsg) -> list[Item]:
    """A VALUES datagram's items as Outputs items (arrays for shapes)."""
    out = []
    for kind, name, payload in msg.items:
        if kind == ValueKind.SCALAR:
            out.append(Item("scalar", name, float(payload)))
        elif kind == ValueKind.GRID:
            rows, cols, extent, values = payload
            out.append(Item("grid", name, np.asarray(values, dtype=float).reshape(rows, cols), tuple(extent)))
        else:
            out.append(Item(_NAMES[kind], name, np.asarray(payload, dtype=float).reshape(-1, 2)))
    return out
