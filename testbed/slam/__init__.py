"""Active EKF-SLAM: multi-step look-ahead trajectory planning (SPEC §8, seed 001).

Pure library (numpy only; no sockets, no physics, no plotting), split by job:

- :mod:`.models`: the robot's process model (S 18) and the range–bearing sensor (S 20);
- :mod:`.ekf`: EKF-SLAM over the pose and all beacons (S 5)–(S 9), beacon initialisation;
- :mod:`.planner`: the planners behind one interface (:class:`Planner`): circle, greedy and the
  multi-step look-ahead (shrinking / receding horizon), with the exact tree search;
- :mod:`.simulation`: the paper's seeded Monte-Carlo study (Table I).

An agent runs, every step: ``ekf.predict(v, γ)`` on odometry, ``ekf.update(observations)`` on the
beacon datagrams, then ``γ = planner.next_control(ekf.estimate, steps_left)``.
"""

from .ekf import BeaconObservation, SlamEKF, SlamEstimate, add_beacon, predict, update
from .errors import SlamArgumentError
from .models import MotionModel, RangeBearingSensor, wrap_angle
from .planner import (
    CirclePlanner,
    GreedyPlanner,
    MultiStepPlanner,
    Planner,
    PlanningModel,
    PlanResult,
    brute_force_plan,
    final_trace_lower_bound,
    plan_sequence,
    predicted_estimate,
    zero_innovation_rollout,
)

__all__ = [
    "BeaconObservation",
    "CirclePlanner",
    "GreedyPlanner",
    "MotionModel",
    "MultiStepPlanner",
    "PlanResult",
    "Planner",
    "PlanningModel",
    "RangeBearingSensor",
    "SlamArgumentError",
    "SlamEKF",
    "SlamEstimate",
    "add_beacon",
    "brute_force_plan",
    "final_trace_lower_bound",
    "plan_sequence",
    "predict",
    "predicted_estimate",
    "update",
    "wrap_angle",
    "zero_innovation_rollout",
]
