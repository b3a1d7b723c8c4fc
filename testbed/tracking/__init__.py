"""Active target tracking with mobile, heterogeneous sensors (Zhou & Roumeliotis; SPEC §7).

Pure library (numpy, scipy, filterpy, numba; no sockets, no physics), split by job:

- :mod:`.models`: constant-velocity target model, distance/bearing measurement models,
  :class:`SensorModel` for heterogeneous teams;
- :mod:`.ekf`: the target EKF (:class:`TargetEKF`), heterogeneous stacked updates in information
  form (O(M) in the number of sensors);
- :mod:`.objective`: posterior position information (Z 22) and ``tr(I⁻¹)``;
- :mod:`.geometry`: each sensor's feasible set, its four cases and its target-facing boundary;
- :mod:`.single_sensor`: the exact one-sensor optimum (:func:`next_sensing_location`; many
  independent sensors at once: :func:`solve_single_sensors`);
- :mod:`.gsr`: Gauss–Seidel relaxation for M sensors (Algorithm 1);
- ``._kernels``: the compiled (numba) inner loops of the solver, the GSR sweep, GBES and GDC;
- :mod:`.baselines`: GBES, GDC and RM;
- :mod:`.planner`: the team entry point (:func:`plan_sensing_locations`, :func:`plan_from_ekf`);
- :mod:`.simulation`: the paper's seeded Monte-Carlo study.
"""

from .ekf import Observation, TargetEKF
from .errors import TrackingArgumentError
from .geometry import FeasibleCase
from .gsr import GSRResult, gauss_seidel
from .models import SensorModel, constant_velocity_model
from .objective import posterior_information, posterior_trace
from .planner import METHODS, PlannerOptions, TeamPlan, plan_from_ekf, plan_sensing_locations
from .single_sensor import (
    SingleSensorSolution,
    SingleSensorSolutions,
    next_sensing_location,
    solve_single_sensor,
    solve_single_sensors,
)

__all__ = [
    "FeasibleCase",
    "GSRResult",
    "METHODS",
    "Observation",
    "PlannerOptions",
    "SensorModel",
    "SingleSensorSolution",
    "SingleSensorSolutions",
    "TargetEKF",
    "TeamPlan",
    "TrackingArgumentError",
    "constant_velocity_model",
    "gauss_seidel",
    "next_sensing_location",
    "plan_from_ekf",
    "plan_sensing_locations",
    "posterior_information",
    "posterior_trace",
    "solve_single_sensor",
    "solve_single_sensors",
]
