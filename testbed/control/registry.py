"""Controllers by scenario name: the plug-in loader (``testbed.plugin.loading``) for code that
builds one outside a run (tests, tools). A name is an entry-point name of the
``testbed.controllers`` group (the built-ins ``waypoint``, ``idle``, ``coverage``, ``slam`` are
this project's own entries) or an import path ``module:Class``; there is no other registry.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..plugin import Controller, PluginError, Setup, hand_made_world
from ..plugin.loading import available as _available
from ..plugin.loading import construct, load_class, validate_params


def available() -> list[str]:
    """Installed controller names, sorted."""
    return _available(Controller)


def uses_peers(name: str) -> bool:
    """Whether the controller ``name`` reads its peers' shared estimates (its class's ``uses_peers``)."""
    return bool(load_class(name, Controller).uses_peers)


def create(name: str, params: Mapping[str, object] | None = None, rng: np.random.Generator | None = None,
           setup: Setup | None = None) -> Controller:
    """Build the controller ``name`` from plain parameters (validated against its ``Params``);
    without a ``setup``, for robot 0 of a hand-made 5 m x 5 m world."""
    cls = load_class(name, Controller)
    value, problems = validate_params(cls, dict(params or {}))
    if problems:
        raise PluginError(f"controller {name!r}: " + "; ".join(f"{loc}: {msg}" if loc else msg for loc, msg in problems))
    if setup is None:
        world = hand_made_world()
        setup = Setup(world.robots[0], world, rng if rng is not None else np.random.default_rng(0))
    return construct(cls, value, setup)
