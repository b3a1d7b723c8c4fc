"""A scenario's plug-ins: the ``Setup`` each is built with, and the checks that need the whole scenario.

``Agent`` (schema) resolves its controller and estimator classes and checks their parameters;
what needs the whole scenario, the world a plug-in is built in, is here: building each
robot's plug-ins once at load (their constructors' own checks), and the names their scalars
may take.
"""

from __future__ import annotations

import numpy as np

from ..plugin.types import Obstacle, Pose, RobotInfo, RobotLimits, Setup, World

#: The series every robot has already; a plug-in's scalar may not take one of these names.
RESERVED_SCALARS = frozenset({"x_m", "y_m", "speed_mps", "command_v_mps", "command_omega_radps", "contacts",
                              "nearest_robot_m", "nearest_obstacle_m", "estimation_error_m"})


def world_of(scn) -> World:
    """The scenario's arena, obstacles and robots as the plug-in API's World."""
    robots = []
    for i, r in enumerate(scn.robots):
        fw = r.model.firmware
        limits = RobotLimits(fw.v_max_mps, fw.omega_max_radps, fw.track_width_eff_m, r.model.encoder.counts_per_m)
        robots.append(RobotInfo(r.id, i, r.role, r.drive, Pose(*(float(v) for v in r.pose)), limits,
                                float(r.sensing.peak), float(r.sensing.radius_m)))
    obstacles = tuple(Obstacle(o.id, float(o.position_m[0]), float(o.position_m[1]), float(o.radius_m))
                      for o in scn.obstacles)
    return World(tuple(float(v) for v in scn.arena.size_m), obstacles, tuple(robots), float(scn.physics.control_hz))


def setup_for(scn, index: int, rng: np.random.Generator, world: World | None = None) -> Setup:
    """Robot ``index``'s Setup in ``scn`` with its Generator ``rng``."""
    world = world or world_of(scn)
    return Setup(world.robots[index], world, rng, scn)


def construction_problems(scn) -> list[tuple[str, str]]:
    """Build every agent robot's controller and estimator once (those whose class allows it), as
    the run will: a constructor that raises is a scenario error, named by its path."""
    from ..plugin.loading import PluginError, construct
    out = []
    world = None
    for i, r in enumerate(scn.robots):
        if r.drive != "agent":
            continue
        a = r.agent
        for key, cls, params in (("controller", a.controller_class, a.controller_params),
                                 ("estimator", a.estimator_class, a.estimator_params_value)):
            if not cls.construct_on_validate:
                continue
            world = world or world_of(scn)
            try:
                construct(cls, params, setup_for(scn, i, np.random.default_rng(0), world))
            except PluginError as exc:
                out.append((f"robots[{i}].agent.{key}", str(exc)))
    return out


def declared_scalars(robot) -> tuple[str, ...]:
    """The scalar series a robot's controller declares, so that its VALUES are summarised and
    ``expect:`` may name them before anything runs. An external robot's ``agent.controller`` says
    which class its outside program runs (an SDK program with the same class, say); its default,
    idle, declares none."""
    return robot.agent.controller_class.scalars if robot.drive in ("agent", "external") else ()


def scalar_problems(scn) -> list[tuple[str, str]]:
    """A declared scalar that would shadow a series every robot has."""
    out = []
    for i, r in enumerate(scn.robots):
        clash = sorted(set(declared_scalars(r)) & RESERVED_SCALARS)
        if clash:
            out.append((f"robots[{i}].agent.controller", f"its scalars {clash} are names of the robot's own series; "
                        "rename them"))
    return out
