"""Safe coverage control (thesis chapters 2, 3 and 5) as pure numpy maths.

Modules, by job:

* :mod:`~testbed.coverage.params`: frozen parameter dataclasses with the thesis defaults;
* :mod:`~testbed.coverage.objectives`: avoidance and proximity objectives, gradients, δ-norm;
* :mod:`~testbed.coverage.sensing`: the sensing function (T 10);
* :mod:`~testbed.coverage.grid`: the coverage grid, trapezoid weights, sensing windows;
* :mod:`~testbed.coverage.maps`: coverage maps, coverage error, coverage gradient (T 13);
* :mod:`~testbed.coverage.unicycle`: the unicycle law (T 15)–(T 20);
* :mod:`~testbed.coverage.controller`: one robot's controller object.

Knows nothing of sockets or PyBullet.
"""

from .controller import ControllerDiagnostics, CoverageController
from .grid import THESIS_GRID, Grid, Window
from .maps import (
    CoverageMap,
    Footprint,
    GlobalCoverage,
    Increment,
    SensingTrace,
    coverage_error,
    coverage_gradient,
    coverage_gradient_full,
    coverage_rate_full,
    footprint,
    sensing_full,
    update_full,
)
from .objectives import (
    avoidance_gradient,
    avoidance_objective,
    avoidance_proximity,
    delta_norm,
    proximity_gradient,
    proximity_objective,
)
from .params import (
    THESIS_OBSTACLES_M,
    AvoidanceParams,
    ControllerParams,
    HeadingMode,
    PairParams,
    ProximityParams,
    SensingParams,
    UnicycleGains,
)
from .sensing import sensing, sensing_derivative
from .unicycle import UnicycleCommand, thesis_desired_angle, unicycle_command, wrap_angle

__all__ = [
    "AvoidanceParams",
    "ControllerDiagnostics",
    "ControllerParams",
    "CoverageController",
    "CoverageMap",
    "Footprint",
    "GlobalCoverage",
    "Grid",
    "HeadingMode",
    "Increment",
    "PairParams",
    "ProximityParams",
    "SensingParams",
    "SensingTrace",
    "THESIS_GRID",
    "THESIS_OBSTACLES_M",
    "UnicycleCommand",
    "UnicycleGains",
    "Window",
    "avoidance_gradient",
    "avoidance_objective",
    "avoidance_proximity",
    "coverage_error",
    "coverage_gradient",
    "coverage_gradient_full",
    "coverage_rate_full",
    "delta_norm",
    "footprint",
    "proximity_gradient",
    "proximity_objective",
    "sensing",
    "sensing_derivative",
    "sensing_full",
    "thesis_desired_angle",
    "unicycle_command",
    "update_full",
    "wrap_angle",
]
