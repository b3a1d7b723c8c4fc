"""Your own controllers and estimators in the loop: the plug-in API (version 1).

Write a class that subclasses ``Controller`` (or ``Estimator``), declare its parameters in
``Params``, and name it in a scenario (``agent.controller: my_lab.laws:GoToPoint``, or an
entry-point name of the ``testbed.controllers`` group). The same class runs in an agent
process over UDP, in an in-process run, in an outside program through ``testbed.agent_sdk``,
and in a plain unit test fed hand-made ``Observation`` values.

Everything a plug-in may import from the testbed is re-exported here; the rest of the package
is not part of this API and may change without a version change.
"""

from .interfaces import API_VERSION, Controller, Estimator
from .loading import PluginError, available, load_class
from .outputs import Outputs
from .types import (STOP, Command, Estimate, Observation, Obstacle, Odometry, Pose, RobotInfo, RobotLimits, Setup,
                    World, hand_made_world)

__all__ = ["API_VERSION", "STOP", "Command", "Controller", "Estimate", "Estimator", "Observation", "Obstacle",
           "Odometry", "Outputs", "PluginError", "Pose", "RobotInfo", "RobotLimits", "Setup", "World", "available",
           "hand_made_world", "load_class"]
