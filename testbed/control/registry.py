"""Controller registry: scenario name → factory (``'waypoint'``, ``'idle'``, ``'coverage'``, ``'slam'``).

A factory takes the controller's parameter mapping (plain data from the scenario) and the
robot's numpy Generator, and returns a ``Controller``. Unknown names and unknown parameters are
errors.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from testbed.control.base import Controller
from testbed.control.idle import IdleController
from testbed.control.slam import slam_from_params
from testbed.control.waypoint import waypoint_from_params

Factory = Callable[[Mapping[str, object], "np.random.Generator | None"], Controller]


def _idle(params: Mapping[str, object], rng: np.random.Generator | None) -> Controller:
    if params:
        raise ValueError(f"idle controller: takes no parameters, got {sorted(params)}")
    return IdleController()


def _coverage(params: Mapping[str, object], rng: np.random.Generator | None) -> Controller:
    from testbed.control.coverage import coverage_from_params  # numpy-heavy maths, loaded on demand
    return coverage_from_params(params, rng)


_REGISTRY: dict[str, Factory] = {"waypoint": waypoint_from_params, "idle": _idle, "coverage": _coverage,
                                 "slam": slam_from_params}
# Whether the controller reads its peers' poses (the ``peers`` of ``compute``): an agent sends
# its STATE only to the peers that use it (every STATE wakes a process, and N agents sharing
# with every other make N (N - 1) datagrams per sharing tick).
_USES_PEERS: dict[str, bool] = {"waypoint": False, "idle": False, "coverage": True, "slam": False}


def register(name: str, factory: Factory, uses_peers: bool = True) -> None:
    """Add a controller under ``name``; re-registering a name is an error. ``uses_peers``: its
    ``compute`` reads the peers' poses (then the other agents send it their STATE)."""
    if name in _REGISTRY:
        raise ValueError(f"controller registry: {name!r} is already registered")
    _REGISTRY[name] = factory
    _USES_PEERS[name] = bool(uses_peers)


def uses_peers(name: str) -> bool:
    """Whether the controller registered as ``name`` reads its peers' poses."""
    if name not in _REGISTRY:
        raise ValueError(f"controller registry: unknown controller {name!r}; available: {available()}")
    return _USES_PEERS[name]


def available() -> list[str]:
    """Registered controller names, sorted."""
    return sorted(_REGISTRY)


def create(name: str, params: Mapping[str, object] | None = None,
           rng: np.random.Generator | None = None) -> Controller:
    """Build the controller registered as ``name`` from its parameters."""
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"controller registry: unknown controller {name!r}; available: {available()}") from None
    return factory(dict(params or {}), rng)
