"""The plug-ins an outside agent hosts, built as a scenario would build them.

A controller class gets its parameters validated against its ``Params`` (each problem named)
and is constructed with the robot's ``Setup``; an instance is used as it is. The estimator is
the default one (``thesis_kalman``, tuned by the robot's agent block of the scenario) unless the
caller brings their own.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..plugin import API_VERSION, Estimator, PluginError, Setup
from ..plugin.loading import construct, validate_params
from ..scenario.seeds import agent_rng


def robot_index(scn, robot: int | str) -> int:
    """The index of ``robot`` (its id, or its index) in the scenario, checked to be driven from
    outside: a robot whose agent the run spawns already has one listening on its port."""
    ids = [r.id for r in scn.robots]
    if isinstance(robot, str) and robot in ids:
        index = ids.index(robot)
    else:
        try:
            index = int(robot)
        except (TypeError, ValueError):
            raise LookupError(f"no robot {robot!r}; the scenario's robots are {ids}") from None
        if not 0 <= index < len(ids):
            raise LookupError(f"no robot {robot!r}; the scenario's robots are {ids} (indices 0 to {len(ids) - 1})")
    drive = scn.robots[index].drive
    if drive != "external":
        raise ValueError(f"robot {ids[index]!r} has drive: {drive}; an outside program drives a robot whose scenario "
                         f"entry says drive: external")
    return index


def default_rng(scn, index: int) -> np.random.Generator:
    """The Generator a robot's plug-ins get when the caller names no seed: the stream the run's
    own agent of that robot would give them (testbed.scenario.seeds), so a class hosted here
    draws what it draws when the run spawns its agent."""
    return agent_rng(scn, index)


def build(kind: type, plugin: object, setup: Setup, params: Mapping | None) -> object:
    """``plugin`` if it is already a ``kind`` (Controller / Estimator) instance, else the class
    built with ``params`` validated against its Params; PluginError / TypeError otherwise."""
    what = kind.__name__
    if isinstance(plugin, kind):
        if params:
            raise ValueError(f"params are given for a {what} instance ({type(plugin).__name__}); "
                             f"pass its class instead")
        return plugin
    if not (isinstance(plugin, type) and issubclass(plugin, kind)):
        raise TypeError(f"expected a testbed.plugin.{what} subclass or instance, got {plugin!r}")
    name = f"{plugin.__module__}:{plugin.__qualname__}"
    if getattr(plugin, "__abstractmethods__", None):
        raise PluginError(f"{name} does not implement {', '.join(sorted(plugin.__abstractmethods__))} of "
                          f"testbed.plugin.{what}")
    if plugin.api_version != API_VERSION:
        raise PluginError(f"{name} is written for plug-in API version {plugin.api_version!r}; this testbed speaks "
                          f"version {API_VERSION}")
    value, problems = validate_params(plugin, dict(params or {}))
    if problems:
        raise PluginError(f"{name}: bad params: " + "; ".join(f"{loc or '(params)'}: {msg}" for loc, msg in problems))
    return construct(plugin, value, setup)


def default_estimator(setup: Setup) -> Estimator:
    """The scenario's default estimator, ``thesis_kalman``, with the robot's agent block's tuning."""
    from ..estimation.fusion import ThesisFusion
    return ThesisFusion(None, setup)


__all__ = ["build", "default_estimator", "default_rng", "robot_index"]
