"""Outputs (what a controller records) refuses at the user's call what the VALUES codec would
refuse later, and everything it accepts travels in VALUES unchanged."""

import math

import numpy as np
import pytest

from testbed.plugin import Outputs
from testbed.plugin.outputs import MAX_GRID_CELLS, MAX_ITEMS, MAX_POINTS
from testbed.plugin.wire import items_of, values_messages
from testbed.protocol import decode


def _round_trip(items):
    out = []
    for msg in values_messages(3, 17, 0.17, items):
        out += items_of(decode(msg.encode()))
    return out


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_a_scalar_that_is_not_finite_is_refused_at_the_call(value):
    out = Outputs(("cost",))
    with pytest.raises(ValueError, match="cost.*not finite"):
        out.scalar("cost", value)
    assert out.items == []


def test_an_undeclared_scalar_and_a_non_number_are_refused():
    out = Outputs(("cost",))
    with pytest.raises(ValueError, match="not declared"):
        out.scalar("other", 1.0)
    with pytest.raises(TypeError, match="expected a number"):
        out.scalar("cost", "high")


@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e39])
def test_a_grid_that_is_not_finite_in_float32_is_refused(bad):
    values = np.zeros((4, 5))
    values[2, 3] = bad
    with pytest.raises(ValueError, match="finite and within float32"):
        Outputs().grid("density", values, (0.0, 1.0, 0.0, 1.0))


def test_points_that_are_not_finite_are_refused():
    with pytest.raises(ValueError, match="finite"):
        Outputs().points("p", [[0.0, 1.0], [np.nan, 0.0]])


def test_the_largest_items_outputs_accepts_travel_in_values():
    out = Outputs(("cost",))
    xy = np.random.default_rng(1).uniform(-5, 5, (MAX_POINTS, 2))
    grid = np.arange(MAX_GRID_CELLS, dtype=float).reshape(100, MAX_GRID_CELLS // 100)
    out.scalar("cost", 2.5)
    out.points("cloud", xy)
    out.line_strip("path", xy[::-1])
    out.grid("density", grid, (0.0, 4.0, 0.0, 4.0))
    items = out.clear()
    back = _round_trip(items)
    assert [(i.kind, i.name) for i in back] == [(i.kind, i.name) for i in items]
    assert back[0].value == 2.5
    np.testing.assert_array_equal(back[1].value, xy)
    np.testing.assert_array_equal(back[2].value, xy[::-1])
    np.testing.assert_array_equal(back[3].value, grid.astype(np.float32))  # float32 on the wire
    assert back[3].extent == (0.0, 4.0, 0.0, 4.0)


def test_one_more_point_or_cell_than_a_datagram_holds_is_refused():
    with pytest.raises(ValueError, match=f"at most {MAX_POINTS}"):
        Outputs().points("cloud", np.zeros((MAX_POINTS + 1, 2)))
    with pytest.raises(ValueError, match=f"at most {MAX_GRID_CELLS}"):
        Outputs().grid("density", np.zeros((1, MAX_GRID_CELLS + 1)), (0.0, 1.0, 0.0, 1.0))


def test_a_second_value_of_a_name_in_one_tick_replaces_the_first_and_items_are_capped():
    out = Outputs(("cost",))
    out.scalar("cost", 1.0)
    out.scalar("cost", 2.0)
    assert [(i.name, i.value) for i in out.items] == [("cost", 2.0)]
    for k in range(MAX_ITEMS - 1):
        out.points(f"p{k}", [[0.0, 0.0]])
    with pytest.raises(ValueError, match=f"at most {MAX_ITEMS}"):
        out.points("one_more", [[0.0, 0.0]])
    assert len(out.clear()) == MAX_ITEMS and out.items == []
