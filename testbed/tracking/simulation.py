"""The paper's simulation study (Z §VI) as a pure, seeded loop (no physics, no processes).

One episode: the target moves with the constant-velocity model; every step the EKF predicts,
the chosen method plans every sensor's next position from the prediction, the sensors move there
exactly, measure the *true* target with noise, and the EKF updates. Recorded per step: trace of
the position covariance and the position error.

Choices where the paper is silent (see also SPEC §7):
- ``P(0|0) = diag(10, 10, 100, 100)`` (m², m²/s²): covers the initial errors (2, −2) m and
  (−8, 6) m/s at about one standard deviation;
- the sensors' 5 m disc is centred 20 m from the target's start along +x;
- sensor headings are 0 (the planner does not depend on them);
- all sensors always see the target (no sensing range in the study).
Random streams per run are seeded from ``(seed, run)`` and shared across methods (common random
numbers), so methods differ only by their decisions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .ekf import Observation, TargetEKF
from .errors import TrackingArgumentError
from .models import SensorModel, constant_velocity_model, wrap_angle
from .planner import METHODS, PlannerOptions, plan_sensing_locations

__all__ = [
    "TrackingSetup",
    "EpisodeResult",
    "PAPER_TWO_SENSORS",
    "PAPER_THREE_SENSORS",
    "initial_sensor_positions",
    "run_episode",
    "monte_carlo",
    "pursuit_distances",
    "closing_in",
]


@dataclass(frozen=True)
class TrackingSetup:
    """One simulation setup; defaults are the paper's (Z §VI-A).

    Attributes:
        name: label for reports.
        sensors: the team's sensor models.
        dt_s: time step δt, s.
        q: acceleration noise intensity, m²/s³.
        steps: number of time steps.
        x0_true: true initial target state (4,), m and m/s.
        x0_est: initial estimate ``x̂_T(0|0)``.
        P0_diag: diagonal of ``P(0|0)``.
        v_max: sensor speed limit, m/s.
        rho: minimum distance to the predicted target, m.
        disc_centre: centre of the disc the sensors start in, m.
        disc_radius: its radius, m.
    """

    name: str
    sensors: tuple[SensorModel, ...]
    dt_s: float = 0.1
    q: float = 1.0
    steps: int = 50
    x0_true: tuple[float, float, float, float] = (0.0, 0.0, -8.0, 6.0)
    x0_est: tuple[float, float, float, float] = (2.0, -2.0, 0.0, 0.0)
    P0_diag: tuple[float, float, float, float] = (10.0, 10.0, 100.0, 100.0)
    v_max: float = 12.0
    rho: float = 2.0
    disc_centre: tuple[float, float] = (20.0, 0.0)
    disc_radius: float = 5.0

    def with_sensors(self, sensors: tuple[SensorModel, ...], name: str | None = None) -> "TrackingSetup":
        """A copy with another team (e.g. M identical sensors for the timing study)."""
        from dataclasses import replace

        return replace(self, sensors=tuple(sensors), name=name or self.name)


#: (a) Two identical distance-and-bearing sensors, σ_d² = 4 m², σ_θ² = 0.5 rad².
PAPER_TWO_SENSORS = TrackingSetup(
    name="two identical distance+bearing sensors",
    sensors=(SensorModel.distance_bearing(2.0, 0.5**0.5),) * 2,
)
#: (b) Three heterogeneous sensors: distance+bearing (4, 0.5), bearing-only (0.25), distance-only (2).
PAPER_THREE_SENSORS = TrackingSetup(
    name="three heterogeneous sensors",
    sensors=(
        SensorModel.distance_bearing(2.0, 0.5**0.5),
        SensorModel.bearing_only(0.25**0.5),
        SensorModel.distance_only(2.0**0.5),
    ),
)


@dataclass(frozen=True)
class EpisodeResult:
    """One episode's record; index 0 is time step 0 (before any planning).

    Attributes:
        trace: (steps+1,) trace of the posterior position covariance, m².
        error: (steps+1,) norm of the position estimation error, m.
        plan_time_s: (steps,) CPU time of each planning call, s.
        update_time_s: (steps,) CPU time of each filter update, s.
        sensor_paths: (steps+1, M, 2) sensor positions, m.
        target_true: (steps+1, 4) true target states.
        target_est: (steps+1, 4) posterior estimates.
    """

    trace: np.ndarray
    error: np.ndarray
    plan_time_s: np.ndarray
    sensor_paths: np.ndarray
    target_true: np.ndarray
    target_est: np.ndarray = field(repr=False)
    update_time_s: np.ndarray = field(default=None, repr=False)


def _streams(seed: int, run: int) -> dict[str, np.random.Generator]:
    names = ("target", "sensors", "measurement", "method")
    return {n: np.random.default_rng([int(seed), int(run), k]) for k, n in enumerate(names)}


class _TeamSensing:
    """A team's measurement models as arrays: a whole time step's measurements in one draw.

    The noise is drawn as :func:`~testbed.tracking.models.simulate_measurement` draws it, sensor
    after sensor, distance before bearing, in one call: a run sees the same numbers as one that
    measured sensor by sensor. Every sensor's heading is 0 (the study's choice).
    """

    def __init__(self, sensors: tuple[SensorModel, ...]) -> None:
        self.has_d = np.array([s.has_distance for s in sensors])
        self.has_b = np.array([s.has_bearing for s in sensors])
        sigma_d = np.array([s.sigma_d_m if s.has_distance else 1.0 for s in sensors])
        sigma_b = np.array([s.sigma_theta_rad if s.has_bearing else 1.0 for s in sensors])
        # The noise's scale as measurement_noise and simulate_measurement give it, sqrt(σ²).
        self.scale_d = np.sqrt(sigma_d**2)[self.has_d]
        self.scale_b = np.sqrt(sigma_b**2)[self.has_b]
        self.sensors = sensors
        stop = np.cumsum(self.has_d.astype(int) + self.has_b)
        start = stop - self.has_d - self.has_b
        self.start, self.stop = start.tolist(), stop.tolist()
        self.draw_d = start[self.has_d]
        self.draw_b = (start + self.has_d)[self.has_b]
        self.draws = int(stop[-1])

    def observe(self, sensor_xy: np.ndarray, target_xy: np.ndarray, rng: np.random.Generator) -> list[Observation]:
        """Every sensor's noisy measurement of the true target, as the fusion centre gets them."""
        noise = rng.standard_normal(self.draws)
        rel = target_xy - sensor_xy
        z = np.empty(self.draws)
        z[self.draw_d] = np.hypot(rel[self.has_d, 0], rel[self.has_d, 1]) + noise[self.draw_d] * self.scale_d
        bearing = wrap_angle(np.arctan2(rel[self.has_b, 1], rel[self.has_b, 0]))
        z[self.draw_b] = wrap_angle(bearing + noise[self.draw_b] * self.scale_b)
        poses = np.column_stack([sensor_xy, np.zeros(len(self.sensors))])
        return [
            Observation(model, pose, z[a:b])
            for model, pose, a, b in zip(self.sensors, poses, self.start, self.stop)
        ]


def initial_sensor_positions(setup: TrackingSetup, rng: np.random.Generator) -> np.ndarray:
    """(M, 2) sensor positions drawn uniformly in the setup's disc, m."""
    m = len(setup.sensors)
    ang = rng.uniform(0.0, 2.0 * np.pi, m)
    rad = setup.disc_radius * np.sqrt(rng.uniform(0.0, 1.0, m))
    return np.asarray(setup.disc_centre) + np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)


def run_episode(
    setup: TrackingSetup,
    method: str,
    seed: int = 0,
    run: int = 0,
    options: PlannerOptions = PlannerOptions(),
) -> EpisodeResult:
    """Simulate one episode of ``setup`` with ``method`` (one of :data:`METHODS`)."""
    if method not in METHODS:
        raise TrackingArgumentError(f"run_episode: method must be one of {METHODS}, got {method!r}")
    rngs = _streams(seed, run)
    phi, qd = constant_velocity_model(setup.dt_s, setup.q)
    chol_q = np.linalg.cholesky(qd)
    ekf = TargetEKF(setup.x0_est, np.diag(setup.P0_diag), setup.dt_s, setup.q)
    x = np.array(setup.x0_true, dtype=float)
    sensors_xy = initial_sensor_positions(setup, rngs["sensors"])
    m = len(setup.sensors)
    steps = int(setup.steps)
    trace = np.empty(steps + 1)
    error = np.empty(steps + 1)
    plan_time = np.empty(steps)
    update_time = np.empty(steps)
    team = _TeamSensing(tuple(setup.sensors))
    paths = np.empty((steps + 1, m, 2))
    truth = np.empty((steps + 1, 4))
    est = np.empty((steps + 1, 4))
    trace[0] = np.trace(ekf.position_cov)
    error[0] = np.linalg.norm(ekf.position - x[:2])
    paths[0], truth[0], est[0] = sensors_xy, x, ekf.x
    for k in range(steps):
        ekf.predict()
        t0 = time.process_time()
        plan = plan_sensing_locations(
            ekf.position_cov,
            sensors_xy,
            ekf.position,
            setup.v_max * setup.dt_s,
            setup.rho,
            setup.sensors,
            method=method,
            rng=rngs["method"],
            options=options,
        )
        plan_time[k] = time.process_time() - t0
        sensors_xy = plan.positions
        x = phi @ x + chol_q @ rngs["target"].standard_normal(4)
        obs = team.observe(sensors_xy, x[:2], rngs["measurement"])
        t0 = time.process_time()
        ekf.update(obs)
        update_time[k] = time.process_time() - t0
        trace[k + 1] = np.trace(ekf.position_cov)
        error[k + 1] = np.linalg.norm(ekf.position - x[:2])
        paths[k + 1], truth[k + 1], est[k + 1] = sensors_xy, x, ekf.x
    return EpisodeResult(trace, error, plan_time, paths, truth, est, update_time)


def monte_carlo(
    setup: TrackingSetup,
    methods=METHODS,
    runs: int = 50,
    seed: int = 0,
    options: PlannerOptions = PlannerOptions(),
) -> dict[str, dict[str, np.ndarray]]:
    """``runs`` seeded episodes per method.

    Returns:
        ``{method: {"mean_trace": (steps+1,), "rms_error": (steps+1,), "plan_time_s": (runs,
        steps), "final_trace": (runs,)}}``; ``rms_error`` is ``sqrt(mean over runs of error²)``.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise TrackingArgumentError(f"monte_carlo: runs must be an int >= 1, got {runs!r}")
    out = {}
    for method in methods:
        eps = [run_episode(setup, method, seed=seed, run=j, options=options) for j in range(runs)]
        traces = np.array([e.trace for e in eps])
        errors = np.array([e.error for e in eps])
        out[method] = {
            "mean_trace": traces.mean(axis=0),
            "rms_error": np.sqrt((errors**2).mean(axis=0)),
            "plan_time_s": np.array([e.plan_time_s for e in eps]),
            "final_trace": traces[:, -1],
        }
    return out


def pursuit_distances(start_xy, target_xy: np.ndarray, max_step_m: float, rho_m: float) -> np.ndarray:
    """The closest any sensor starting at ``start_xy`` can stay to a target on the path
    ``target_xy`` ((steps+1, 2), m): it drives straight at the target's true position, a full
    step ``max_step_m`` each time step but never inside ``rho_m``. Returns (steps+1,) distances, m.
    A planner that closes in cannot do better than this, whatever it knows."""
    target_xy = np.asarray(target_xy, dtype=float)
    p = np.asarray(start_xy, dtype=float).copy()
    out = np.empty(len(target_xy))
    out[0] = np.hypot(*(p - target_xy[0]))
    for k in range(1, len(target_xy)):
        v = target_xy[k] - p
        n = float(np.hypot(*v))
        if n > 0.0:
            p = p + v / n * min(max_step_m, max(n - rho_m, 0.0))
        out[k] = np.hypot(*(p - target_xy[k]))
    return out


def closing_in(setup: TrackingSetup, runs: int, seed: int = 0, method: str = "gsr") -> dict:
    """How far each sensor of ``setup`` stays from the true target, mean over ``runs`` episodes,
    per time step, next to the pursuit bound from the same start (:func:`pursuit_distances`).
    Returns {"steps": [...], "sensors": [{"model": str, "distance_m": [...], "pursuit_m": [...]}]}."""
    d = np.zeros((len(setup.sensors), setup.steps + 1))
    bound = np.zeros_like(d)
    for run in range(runs):
        r = run_episode(setup, method, seed=seed, run=run)
        tgt = r.target_true[:, :2]
        for i in range(len(setup.sensors)):
            d[i] += np.hypot(*(r.sensor_paths[:, i] - tgt).T) / runs
            bound[i] += pursuit_distances(r.sensor_paths[0, i], tgt, setup.v_max * setup.dt_s, setup.rho) / runs
    names = [("distance+bearing" if s.has_distance and s.has_bearing else "distance only" if s.has_distance
              else "bearing only") for s in setup.sensors]
    return {"steps": list(range(setup.steps + 1)), "method": method, "runs": runs,
            "sensors": [{"model": n, "distance_m": d[i].tolist(), "pursuit_m": bound[i].tolist()}
                        for i, n in enumerate(names)]}


def warm_up() -> None:
    """Run every planner and the filter once on a two-step episode, so that the compiled kernels
    are compiled (or loaded from numba's cache) now: on a machine that has never run them this
    takes seconds, which inside a lockstep tick would be a deadline miss."""
    sensors = (SensorModel.distance_bearing(0.1, 0.05), SensorModel.bearing_only(0.05), SensorModel.distance_only(0.1))
    setup = TrackingSetup("warm-up", sensors, steps=2)
    for method in METHODS:
        run_episode(setup, method)
