"""Team entry point: next sensing locations for all sensors, in the global frame.

An agent (or a fusion centre) calls this once per time step δt, after the EKF prediction::

    ekf.predict()
    plan = plan_sensing_locations(ekf.position_cov, sensor_xy, ekf.position,
                                  max_steps=v_max * dt, rhos=rho, sensors=models)
    # drive sensor i to plan.positions[i], measure, then ekf.update(observations)

or :func:`plan_from_ekf` which reads the prediction from a :class:`TargetEKF`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ._checks import finite_positive, per_sensor, points, spd2, vector
from .baselines import _gbes, _gdc, _random_motion
from .ekf import TargetEKF
from .errors import TrackingArgumentError
from .gsr import _gauss_seidel
from .models import SensorModel

__all__ = ["METHODS", "PlannerOptions", "TeamPlan", "plan_sensing_locations", "plan_from_ekf"]

#: The planning methods: the paper's GSR and its three baselines (Z §VI).
METHODS = ("gsr", "gbes", "gdc", "rm")


@dataclass(frozen=True)
class PlannerOptions:
    """Tuning of the planning methods; the defaults are the paper's.

    Attributes:
        gsr_max_sweeps: GSR stops after this many sweeps (4) ...
        gsr_rel_tol: ... or once a sweep changes the objective by less than this fraction (1 %).
        gbes_cells: equal-length arcs per sensor boundary for GBES (24).
        gdc_step: GDC's constant step size (50).
        gdc_iterations: GDC's maximum number of projected descent steps.
    """

    gsr_max_sweeps: int = 4
    gsr_rel_tol: float = 0.01
    gbes_cells: int = 24
    gdc_step: float = 50.0
    gdc_iterations: int = 10

    def __post_init__(self) -> None:
        for name in ("gsr_max_sweeps", "gbes_cells", "gdc_iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise TrackingArgumentError(f"PlannerOptions: {name} must be an int >= 1, got {value!r}")
        finite_positive("PlannerOptions", "gsr_rel_tol", self.gsr_rel_tol)
        finite_positive("PlannerOptions", "gdc_step", self.gdc_step)


@dataclass(frozen=True)
class TeamPlan:
    """Next sensing locations of a team.

    Attributes:
        positions: (M, 2) next positions ``p_Si(k+1)``, global frame, m.
        objective: predicted ``tr(P_pp(k+1|k+1))`` at those positions, m² (from (Z 22), with the
            visible sensors only).
        method: which method produced them.
    """

    positions: np.ndarray
    objective: float
    method: str


def plan_sensing_locations(
    prior_cov_pos,
    sensor_positions,
    target_pred_pos,
    max_steps,
    rhos,
    sensors: Sequence[SensorModel],
    visible=None,
    method: str = "gsr",
    rng: np.random.Generator | None = None,
    options: PlannerOptions = PlannerOptions(),
) -> TeamPlan:
    """Next sensing locations for M sensors, one step ahead (Z §V).

    Args:
        prior_cov_pos: (2, 2) predicted target position covariance ``P_pp(k+1|k)``, m².
        sensor_positions: (M, 2) sensor positions now, global frame, m.
        target_pred_pos: (2,) predicted target position ``p̂_T(k+1|k)``, m.
        max_steps: (M,) or scalar ``v_max,i δt``, m; the step radius is
            ``r_i = min(v_max,i δt, ‖p_Si(k) − p̂_T(k+1|k)‖)`` (Z 23).
        rhos: (M,) or scalar minimum distances ρ_i to the predicted target, m, > 0.
        sensors: M sensor models (heterogeneous teams allowed).
        visible: optional (M,) booleans, whether each sensor will see the target; one that will
            not (``κ = 0``) moves towards the prediction within its constraints, and if nobody
            sees it everybody closes in (Z Remark 2). Default: all visible.
        method: ``"gsr"`` (default), ``"gbes"``, ``"gdc"`` or ``"rm"``.
        rng: required for ``"rm"``.
        options: method tuning (:class:`PlannerOptions`).

    Returns:
        The plan: positions in the global frame and the predicted objective.
    """
    owner = "plan_sensing_locations"
    P = spd2(owner, "prior_cov_pos", prior_cov_pos)
    p = points(owner, "sensor_positions", sensor_positions)
    t = vector(owner, "target_pred_pos", target_pred_pos, 2)
    m = p.shape[0]
    if m == 0:
        raise TrackingArgumentError(f"{owner}: need at least one sensor")
    steps = per_sensor(owner, "max_steps", max_steps, m, positive=False)
    rho = per_sensor(owner, "rhos", rhos, m, positive=True)
    sensors = tuple(sensors)
    if len(sensors) != m or not all(isinstance(s, SensorModel) for s in sensors):
        raise TrackingArgumentError(
            f"{owner}: sensors must be {m} SensorModel objects, one per sensor position, "
            f"got {len(sensors)} items"
        )
    if visible is None:
        vis = np.ones(m, dtype=bool)
    else:
        vis = np.asarray(visible)
        if vis.shape != (m,) or vis.dtype != bool:
            raise TrackingArgumentError(
                f"{owner}: visible must be a boolean array of shape ({m},), got "
                f"{vis.dtype} of shape {vis.shape}"
            )
    if method not in METHODS:
        raise TrackingArgumentError(f"{owner}: method must be one of {METHODS}, got {method!r}")
    if not isinstance(options, PlannerOptions):
        raise TrackingArgumentError(f"{owner}: options must be a PlannerOptions")
    c = p - t
    r = np.minimum(steps, np.hypot(c[:, 0], c[:, 1]))
    w = np.array([s.info_weights for s in sensors]) * vis[:, None]
    # P is symmetric positive definite (checked): its inverse written out, as LAPACK's call costs
    # more than a small team's whole plan.
    prior_info = np.array([[P[1, 1], -P[0, 1]], [-P[1, 0], P[0, 0]]]) / (P[0, 0] * P[1, 1] - P[0, 1] * P[1, 0])
    # Every argument is checked by now: the methods' cores skip their own checks.
    if method == "gsr":
        s = _gauss_seidel(prior_info, c, r, rho, w, options.gsr_max_sweeps, options.gsr_rel_tol).s
    elif method == "gbes":
        s = _gbes(prior_info, c, r, rho, w, options.gbes_cells)
    elif method == "gdc":
        s = _gdc(prior_info, c, r, rho, w, options.gdc_step, options.gdc_iterations)
    else:
        if not isinstance(rng, np.random.Generator):
            raise TrackingArgumentError(
                f"{owner}: method 'rm' needs rng, a numpy.random.Generator, got {type(rng).__name__}"
            )
        s = _random_motion(c, r, rho, rng, w)
    # (Z 22) at the plan, the visible sensors only; one on the prediction adds nothing.
    x, y = s[:, 0], s[:, 1]
    rr = x * x + y * y
    seen = (w[:, 0] + w[:, 1] > 0.0) & (rr > 0.0)
    if seen.any():
        x, y, rr, a, b = x[seen], y[seen], rr[seen], w[seen, 0], w[seen, 1]
        ka, kb = a / rr, b / (rr * rr)
        i00 = prior_info[0, 0] + ka @ (x * x) + kb @ (y * y)
        i01 = prior_info[0, 1] + (ka - kb) @ (x * y)
        i11 = prior_info[1, 1] + ka @ (y * y) + kb @ (x * x)
        objective = (i00 + i11) / (i00 * i11 - i01 * i01)
    else:
        objective = float(np.trace(P))
    return TeamPlan(positions=s + t, objective=float(objective), method=method)


def plan_from_ekf(
    ekf: TargetEKF,
    sensor_positions,
    max_steps,
    rhos,
    sensors: Sequence[SensorModel],
    visible=None,
    method: str = "gsr",
    rng: np.random.Generator | None = None,
    options: PlannerOptions = PlannerOptions(),
) -> TeamPlan:
    """:func:`plan_sensing_locations` with the prediction read from ``ekf``.

    Call it right after ``ekf.predict()``, so that ``ekf.position`` and ``ekf.position_cov`` are
    ``p̂_T(k+1|k)`` and ``P_pp(k+1|k)``.
    """
    if not isinstance(ekf, TargetEKF):
        raise TrackingArgumentError(
            f"plan_from_ekf: ekf must be a TargetEKF, got {type(ekf).__name__}"
        )
    return plan_sensing_locations(
        ekf.position_cov,
        sensor_positions,
        ekf.position,
        max_steps,
        rhos,
        sensors,
        visible=visible,
        method=method,
        rng=rng,
        options=options,
    )
