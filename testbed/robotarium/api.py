"""``Robotarium``: the Robotarium's Python API on the testbed's physics, mocap and recording.

Written from the Robotarium Python simulator's public API (release 2.1.0, its `ARobotarium`
constants and `Robotarium` methods; the older 1.x attribute names are accepted too), not from
its code. A script's calls mean here what they mean there, with the robots simulated by the
testbed: torque-limited motors and the firmware's PI loop under every command, poses from the
simulated overhead camera (its noise, latency and lost frames), a Rerun recording and a
metrics.json. Where the testbed cannot honour a call it says so when the call is made.
"""

from __future__ import annotations

import atexit
import sys
from pathlib import Path

import numpy as np

from .rules import Limits, random_poses
from .session import Options, Session

#: Set by `testbed robotarium` before it runs a script; a script that imports this module
#: itself gets the defaults.
OPTIONS = Options()

# Strong references: a script's Robotarium must outlive the script's own namespace (runpy drops
# it when the script ends), so that one that never called debug() still gets its outputs.
_LIVE: list["Robotarium"] = []
_LAST: list[dict] = []   # the metrics of the Robotarium that ended last

_KEYWORDS = ("number_of_robots", "show_figure", "sim_in_real_time", "initial_conditions", "use_distance_sensors",
             "obstacles", "skip_initialization", "show_arena_boundaries", "show_robot_patches",
             "show_distance_endpoints", "show_distance_rays", "show_obstacles")


def _fail(message: str) -> None:
    # The Robotarium reports a misuse with an AssertionError naming the argument; scripts and
    # courses are written against that, so the testbed raises the same kind (explicitly:
    # `assert` statements vanish under python -O).
    raise AssertionError(message)


class Robotarium:
    """The Robotarium's simulator class, run on the testbed.

    Keywords as the Robotarium's: ``number_of_robots`` (1 to 50), ``show_figure``,
    ``sim_in_real_time``, ``initial_conditions`` (a 3 x N array of [x; y; theta], or empty for
    random collision-free poses), ``skip_initialization``; ``use_distance_sensors`` and
    ``obstacles`` are refused (the testbed simulates neither yet); the ``show_*`` drawing
    options are accepted and ignored (the Rerun recording is the picture).

    The robots start at their initial conditions: the Robotarium's drive-onto-the-testbed phase
    is not simulated, as with its ``skip_initialization=True``.
    """

    # The Robotarium's constants (release 2.x), read by scripts as class attributes.
    TIME_STEP = 1.0 / 30.0   # the testbed's 30 Hz control tick; the Robotarium rounds it to 0.033 s
    MAX_LINEAR_VELOCITY = 0.2
    ROBOT_DIAMETER = 0.11
    WHEEL_RADIUS = 0.016
    BASE_LENGTH = 0.11
    COLLISION_DIAMETER = 0.135
    COLLISION_OFFSET = 0.025
    BOUNDARIES = np.array([-1.6, 1.6, -1.0, 1.0])
    ENCODER_COUNTS_PER_REVOLUTION = 28
    MOTOR_GEAR_RATIO = 100.37
    MAX_WHEEL_VELOCITY = MAX_LINEAR_VELOCITY / WHEEL_RADIUS
    MAX_ANGULAR_VELOCITY = 2.0 * (WHEEL_RADIUS / ROBOT_DIAMETER) * (MAX_LINEAR_VELOCITY / WHEEL_RADIUS)

    def __init__(self, **kwargs):
        unknown = sorted(set(kwargs) - set(_KEYWORDS))
        if unknown:
            raise TypeError(f"Robotarium() got unexpected keyword argument(s) {unknown}; it takes {list(_KEYWORDS)}")
        n = kwargs.get("number_of_robots", -1)
        show_figure = kwargs.get("show_figure", False)
        real_time = kwargs.get("sim_in_real_time", True)
        initial = kwargs.get("initial_conditions", np.array([]))
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool):
            _fail(f"number_of_robots must be an integer. Received type {type(n).__name__}.")
        if not 1 <= n <= 50:
            _fail(f"number_of_robots must be between 1 and 50, got {n}.")
        for name in ("show_figure", "sim_in_real_time", "use_distance_sensors", "skip_initialization"):
            if not isinstance(kwargs.get(name, False), (bool, np.bool_)):
                _fail(f"{name} must be a boolean. Received type {type(kwargs[name]).__name__}.")
        if not isinstance(initial, np.ndarray):
            _fail(f"initial_conditions must be a numpy ndarray. Received type {type(initial).__name__}.")
        if kwargs.get("use_distance_sensors", False):
            raise NotImplementedError("use_distance_sensors: the testbed does not simulate the Robotarium's distance "
                                      "sensors yet; run without them")
        if kwargs.get("obstacles") is not None:
            raise NotImplementedError("obstacles: the testbed does not take the Robotarium's line-segment obstacles yet")
        self.number_of_robots = int(n)
        self.show_figure = bool(show_figure)
        limits = Limits(self.WHEEL_RADIUS, self.BASE_LENGTH, self.ROBOT_DIAMETER, self.MAX_LINEAR_VELOCITY,
                        self.COLLISION_DIAMETER, self.COLLISION_OFFSET, tuple(float(b) for b in self.BOUNDARIES))
        opts = _options_for_script()
        rng = np.random.default_rng(np.random.SeedSequence([opts.seed, 0x726F626F]))
        if initial.size == 0:
            initial = random_poses(self.number_of_robots, rng)
        elif initial.shape != (3, self.number_of_robots):
            _fail(f"initial_conditions must be of size 3xN, where N is the number of robots used. Expected a 3 x "
                  f"{self.number_of_robots} array but received a {' x '.join(map(str, initial.shape))} array.")
        elif not np.all(np.isfinite(initial)):
            _fail("initial_conditions must be finite numbers")
        self.initial_conditions = np.array(initial, dtype=float)
        realtime = bool(real_time) if opts.realtime is None else opts.realtime
        if _LIVE:
            raise RuntimeError("a second Robotarium in one script: the testbed runs one per script (call debug() on "
                               "the first one and build the next in a script of its own)")
        try:
            self._session = Session(self.number_of_robots, self.initial_conditions, opts, realtime, limits)
        except ValueError as exc:  # a bad --set, a scenario that does not validate (e.g. robots overlapping)
            raise ValueError(f"Robotarium: {exc}") from None
        _LIVE.append(self)
        self._velocities = np.zeros((2, self.number_of_robots))
        self._called_step_already = True
        self._checked_poses_already = False
        self._finished = False
        self._figure = None
        self._result: dict | None = None

    # --- the Robotarium 1.x names of the constants, on the instance --------------------------
    time_step = property(lambda self: self.TIME_STEP)
    robot_diameter = property(lambda self: self.ROBOT_DIAMETER)
    robot_radius = property(lambda self: self.ROBOT_DIAMETER / 2)
    wheel_radius = property(lambda self: self.WHEEL_RADIUS)
    base_length = property(lambda self: self.BASE_LENGTH)
    max_linear_velocity = property(lambda self: self.MAX_LINEAR_VELOCITY)
    max_angular_velocity = property(lambda self: self.MAX_ANGULAR_VELOCITY)
    max_wheel_velocity = property(lambda self: self.MAX_WHEEL_VELOCITY)
    collision_offset = property(lambda self: self.COLLISION_OFFSET)
    collision_diameter = property(lambda self: self.COLLISION_DIAMETER)
    # 1.x: [x_min, y_min, width, height]
    boundaries = property(lambda self: [float(self.BOUNDARIES[0]), float(self.BOUNDARIES[2]),
                                        float(self.BOUNDARIES[1] - self.BOUNDARIES[0]),
                                        float(self.BOUNDARIES[3] - self.BOUNDARIES[2])])

    @property
    def out(self) -> Path:
        """The run folder: recording.rrd, metrics.json, scenario.resolved.yaml."""
        return self._session.out

    # --- the loop ----------------------------------------------------------------------------
    def get_poses(self) -> np.ndarray:
        """(3, N) [x; y; theta] as the tracker reports them: the simulated camera's latest frame
        (its noise and latency), a robot's last tracked pose while it is not seen."""
        self._live("get_poses")
        if self._checked_poses_already:
            _fail("Can only call get_poses() once per call of step()!")
        self._called_step_already = False
        self._checked_poses_already = True
        return self._session.tracked()

    def set_velocities(self, ids, velocities) -> None:
        """Unicycle velocities [v; omega] (2 x len(ids)) for the robots ``ids``, kept until set
        again; thresholded to the wheels' limit at the next step, as the Robotarium does."""
        self._live("set_velocities")
        ids = np.asarray(ids)
        if ids.dtype == bool:
            _fail("set_velocities: ids must be robot indices (integers), not a boolean mask")
        ids = np.atleast_1d(ids)
        if not np.issubdtype(ids.dtype, np.integer):
            _fail(f"set_velocities: ids must be integers, got {ids.dtype}")
        if ids.size and (ids.min() < 0 or ids.max() >= self.number_of_robots):
            _fail(f"set_velocities: ids must be in 0..{self.number_of_robots - 1}, got {ids.tolist()}")
        v = np.asarray(velocities, dtype=float) if not isinstance(velocities, np.ndarray) else velocities
        if v.ndim == 1 and ids.size == 1 and v.shape == (2,):
            v = v.reshape(2, 1)
        if v.ndim != 2 or v.shape[0] != 2:
            _fail(f"set_velocities: velocities must be a 2 x N array ([v; omega] per column), got shape {v.shape}")
        if v.shape[1] != ids.size:
            _fail(f"set_velocities: {v.shape[1]} velocity column(s) for {ids.size} id(s)")
        if v.shape[1] > self.number_of_robots:
            _fail(f"Column count of velocities ({v.shape[1]}) must be <= number_of_robots ({self.number_of_robots})")
        if not np.all(np.isfinite(v)):
            _fail(f"set_velocities: velocities must be finite numbers, got {v.tolist()}")
        self._velocities[:, ids] = v

    def step(self) -> None:
        """Advance the physics by TIME_STEP: the velocities set so far go to every robot's
        firmware; in real time, waits until the step's wall-clock deadline."""
        self._live("step")
        if self._called_step_already:
            _fail("Make sure you call get_poses before calling step()!")
        self._called_step_already = True
        self._checked_poses_already = False
        self._session.step(self._velocities.copy())

    # --- sensors ---------------------------------------------------------------------------
    def get_encoders(self) -> np.ndarray:
        """(2, N) encoder counts [left; right] since the start (the testbed's encoders)."""
        self._live("get_encoders")
        return self._session.encoders()

    def get_gyros(self) -> np.ndarray:
        """(3, N) angular rates [rad/s]: z is the robot's gyro over the last step; x and y are 0."""
        self._live("get_gyros")
        return self._session.gyros()

    def get_distances(self):
        raise NotImplementedError("get_distances: the testbed does not simulate the Robotarium's distance sensors yet")

    def get_accelerations(self):
        raise NotImplementedError("get_accelerations: the testbed does not simulate an accelerometer")

    def get_magnetic_fields(self):
        raise NotImplementedError("get_magnetic_fields: the testbed does not simulate a magnetometer")

    def get_orientations(self):
        raise NotImplementedError("get_orientations: the testbed does not simulate the Robotarium's orientation sensor")

    def robot_colormap(self):
        import matplotlib.pyplot as plt
        return plt.get_cmap("tab20")

    # --- the figure (drawn off-screen: the recording is the view) ------------------------------
    @property
    def figure(self):
        return self._fig_axes()[0]

    @property
    def axes(self):
        return self._fig_axes()[1]

    _fig = figure
    _axes_handle = axes

    def _fig_axes(self):
        if self._figure is None:
            # A Figure of its own, not pyplot's: no GUI backend, nothing shown, nothing global.
            from matplotlib.figure import Figure
            fig = Figure(figsize=(3.3 * 2.5, 2.1 * 2.5))
            ax = fig.add_subplot()
            b = self.BOUNDARIES
            ax.set_xlim(b[0] - 0.05, b[1] + 0.05)
            ax.set_ylim(b[2] - 0.05, b[3] + 0.05)
            ax.set_aspect("equal")
            ax.plot([b[0], b[1], b[1], b[0], b[0]], [b[2], b[2], b[3], b[3], b[2]], "k-")
            self._figure = (fig, ax)
        return self._figure

    # --- the end ----------------------------------------------------------------------------
    def debug(self) -> dict:
        """End the run: print the Robotarium's report and the testbed's, write metrics.json and
        close the recording; returns what metrics.json stores under ``robotarium``. A second
        call prints the report again."""
        if not self._finished:
            self._finish(error=None, interrupted=False)
        _print_report(self._result["robotarium"], self._session.out)
        return self._result["robotarium"]

    call_at_scripts_end = debug

    def _finish(self, error: str | None, interrupted: bool) -> dict:
        s = self._session
        self._finished = True
        _LIVE.remove(self)
        if self._figure is not None:
            self._figure[0].savefig(s.out / "figure.png", dpi=100)
        s.error = error
        self._result = s.run.finish(interrupted, {"script_error": error})
        _LAST[:] = [self._result]
        return self._result

    def _live(self, what: str) -> None:
        if self._finished:
            _fail(f"{what}: this Robotarium has ended (debug() was called)")


def _options_for_script() -> Options:
    if OPTIONS.name is not None:
        return OPTIONS
    script = Path(sys.argv[0]).stem if sys.argv and sys.argv[0] not in ("", "-c") else ""
    return Options(OPTIONS.out, OPTIONS.seed, OPTIONS.realtime, OPTIONS.overrides, script or "robotarium", OPTIONS.overwrite)


def last_result() -> dict | None:
    """metrics.json of the Robotarium that ended last (None: none has)."""
    return _LAST[0] if _LAST else None


def finish_all(error: str | None = None, interrupted: bool = False, quiet: bool = False) -> list[dict]:
    """End every Robotarium still running (a script that never called debug(), or one that
    raised): their reports printed, their outputs written."""
    out = []
    for r in list(_LIVE):
        r._finish(error, interrupted)
        if not quiet:
            _print_report(r._result["robotarium"], r._session.out)
        out.append(r._result)
    return out


atexit.register(finish_all)


def _print_report(rep: dict, out: Path) -> None:
    p = lambda *a: print(*a, file=sys.stderr)  # noqa: E731
    it = rep["iterations"]
    p(f"\nYour simulation took approximately {it * rep['time_step_s']:.2f} seconds of simulated time "
      f"({it} iterations).")
    by = {c["name"]: c for c in rep["checks"]}
    hard = by["robots_too_close"]["measured"] + by["robots_outside_boundaries"]["measured"]
    if hard == 0 and by["exceeded_actuator_limits"]["measured"] == 0:
        p("No errors or warnings in your simulation! Your script will run on the Robotarium!")
    elif hard == 0:
        n = by["exceeded_actuator_limits"]["measured"]
        p("No hard errors detected, your script will run on the Robotarium!")
        p(f"WARNING: {n} out of {it} (~{100 * n / max(it, 1):.0f}%) timesteps had velocity command(s) exceed "
          "actuator limits.")
    else:
        p("Errors detected, your script will NOT run on the Robotarium!")
        if by["robots_too_close"]["measured"]:
            p(f"\t Simulation had {by['robots_too_close']['measured']} time steps where robots were too close "
              "(potential collision).")
        if by["robots_outside_boundaries"]["measured"]:
            p(f"\t Simulation had {by['robots_outside_boundaries']['measured']} time steps where robots were outside "
              "boundaries.")
    p("The testbed's own checks (the physics, the firmware, the mocap):")
    for c in rep["checks"]:
        if c["source"] == "testbed":
            p(f"  {c['status'].upper():4} {c['name']} = {c['measured']}: {c['what']}")
    p(f"{'PASSED' if rep['passed'] else 'FAILED'}" + ("" if rep["passed"] else f": {', '.join(rep['failed']) or 'the script failed'}")
      + f" (recording and metrics.json in {out})")
