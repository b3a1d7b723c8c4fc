"""The scenario schema: the one place every parameter, its unit and its default live.

A scenario file is plain YAML data validated into frozen pydantic models. Field names carry
their unit (`_m`, `_s`, `_hz`, `_rad`, `_mps`, `_radps`, `_nm`); each field's description is
the reference text of docs/scenarios.md (generated from this module by `testbed schema`), so documentation and validation cannot drift apart.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, PrivateAttr, field_validator, model_validator
from pydantic_core import PydanticCustomError

from ..protocol.signing import DEFAULT_WINDOW_S

FOOT_M = 0.3048


class _Frozen(BaseModel):
    # extra="forbid": a misspelt key is an error, never a silently ignored option.
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


def _numbers(value, n: int, what: str) -> list[float]:
    """Accept a YAML list of exactly n numbers; reject with the shape that was expected."""
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"expected {what}, got {type(value).__name__} {value!r}")
    if len(value) != n:
        raise ValueError(f"expected {what}, got {len(value)} number{'s' if len(value) != 1 else ''}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"expected {what}, got non-number {v!r}")
        if not math.isfinite(v):
            raise ValueError(f"expected {what}, got non-finite {v!r}")
        out.append(float(v))
    return out


def _variances(value, n: int, what: str) -> tuple[float, ...]:
    """A covariance diagonal: n numbers, each > 0."""
    vals = _numbers(value, n, what)
    if any(x <= 0 for x in vals):
        raise ValueError(f"expected positive variances, got {vals}")
    return tuple(vals)


def problems_error(problems: list[tuple[str, str]]) -> PydanticCustomError:
    """One validation error that carries several (relative path, message) problems; the loader
    reports each under its own path, so a validator can report every problem it finds."""
    return PydanticCustomError("problems", "{count} problem(s)", {"count": len(problems), "problems": list(problems)})


_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


def _safe_name(v: str) -> str:
    # Ids and names become Rerun entity paths, file and folder names: no separators, no '..',
    # nothing a shell or a path would read specially.
    if not _SAFE_NAME.fullmatch(v) or ".." in v:
        raise ValueError(f"expected 1-64 letters, digits, '_', '-' or '.', starting with a letter or digit "
                         f"(no '..'), got {v!r}")
    return v


SafeName = Annotated[str, AfterValidator(_safe_name)]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class Physics(_Frozen):
    """PyBullet world settings."""

    hz: int = Field(1000, ge=60, le=10000, description="Physics rate [Hz]; the firmware (PI loop, motors, encoders, gyro) runs at this rate, like the thesis's 1 kHz F28335 loop. Must be a multiple of control_hz.")
    control_hz: int = Field(100, ge=1, le=1000, description="Control tick rate [Hz]: commands are taken and state is recorded once per tick (the thesis's 100 Hz motion-capture rate).")
    solver_iterations: int = Field(10, ge=1, le=200, description="PyBullet constraint-solver iterations per step [-]. About 10 keeps skid-steer turning faithful at ~45 us per robot step.")
    cone_friction: bool = Field(False, description="PyBullet's cone friction model. Off by default: with it on, skid-steer robots cannot turn in place.")
    gravity_mps2: PositiveFloat = Field(9.81, description="Gravitational acceleration [m/s^2], pointing down (-z).")

    @model_validator(mode="after")
    def _rates_divide(self):
        if self.hz % self.control_hz:
            raise ValueError(f"physics.hz ({self.hz}) must be a multiple of physics.control_hz ({self.control_hz})")
        return self


class Arena(_Frozen):
    """The covered area: a rectangle with one corner at the arena-frame origin."""

    size_m: tuple[float, float] = Field((5.0, 5.0), description="Arena extent [m] along x and y, as [width, height]. The thesis arena is 5 m x 5 m.")
    walls: bool = Field(False, description="Walls on the arena's four edges (static boxes in PyBullet, 0.3 m high, their inner faces on the edges): a robot that drives out meets one, a contact of kind robot-wall. The thesis's arena had none drawn and its runs report robots leaving it; off by default, as the thesis.")

    @field_validator("size_m", mode="before")
    @classmethod
    def _size(cls, v):
        w, h = _numbers(v, 2, "[width, height]")
        if w <= 0 or h <= 0:
            raise ValueError(f"expected positive [width, height], got {[w, h]}")
        return (w, h)


class Obstacle(_Frozen):
    """A static cylinder obstacle (assets/urdf/obstacle_cylinder.urdf scaled to radius_m)."""

    id: SafeName = Field(description="Unique obstacle name, used in recordings and metrics (letters, digits, '_', '-', '.').")
    position_m: tuple[float, float] = Field(description="Centre [x, y] in the arena frame [m].")
    radius_m: PositiveFloat = Field(0.1, le=5.0, description="Cylinder radius [m]; the height scales with it (0.5 m at 0.1 m radius).")

    @field_validator("position_m", mode="before")
    @classmethod
    def _pos(cls, v):
        return tuple(_numbers(v, 2, "[x, y]"))


class Motor(_Frozen):
    """One DC motor per side, driving the side's two wheels through a 1:1 chain (a two-wheel
    robot, gritsbot: its one wheel).

    Torque falls linearly with speed: tau = stall_torque * (duty - wheel_speed / no_load_speed),
    duty in [-1, 1]. The limit is real: PyBullet's velocity motors are disabled and the wheels
    are driven in torque mode with exactly this torque.
    """

    stall_torque_nm: PositiveFloat = Field(0.25, le=20.0, description="Motor torque at full duty and zero speed [N m], shared equally by the side's two wheels (a two-wheel robot's wheel gets all of it). 0.25 N m makes the motor, not traction, the limit for a 2 kg robot.")
    no_load_speed_radps: PositiveFloat = Field(15.0, le=500.0, description="Wheel speed at full duty and zero load [rad/s] (15 rad/s = 0.75 m/s at the 0.05 m wheel radius).")


class Firmware(_Frozen):
    """The robot's own low-level loop, simulated at physics rate (thesis eq. 21-22).

    The (v, omega) reference becomes wheel-speed errors with the turn-coupling term
    e_s = turn - (v_R - v_L), turn = omega * track_width_eff_m,
    e_L = v - v_L - k_turn e_s, e_R = v - v_R + k_turn e_s, each fed to a PI controller
    (duty = kp e + ki * integral(e)). The thesis writes e_s = v_2 - v_1 + turn with its turn
    positive clockwise; the SI sign here is counter-clockwise positive. At steady state the
    loop gives v_R - v_L = 2 k_turn / (1 + 2 k_turn) * turn (the thesis structure is
    proportional in the turn), so a larger k_turn tracks the turn rate more closely.
    """

    kp: NonNegFloat = Field(2.0, le=1000.0, description="PI proportional gain [duty per m/s of wheel-speed error].")
    ki: NonNegFloat = Field(10.0, le=100000.0, description="PI integral gain [duty per m of integrated wheel-speed error].")
    k_turn: NonNegFloat = Field(3.0, le=1000.0, description="Turn-coupling gain K_ip_turn of thesis eq. 21 [-].")
    track_width_eff_m: PositiveFloat = Field(0.29, le=5.0, description="Effective track width [m] that converts omega into a wheel-speed difference. A skid-steer robot turns as if its track were wider than the geometric 0.25 m; This model behaves as if its track were about 0.27 m (tools/calibrate_drive.py measures it); the default 0.29 m also makes up part of the loop's proportional turn gain 2 k_turn / (1 + 2 k_turn), giving 85-94 % of the commanded turn rate in place.")
    v_max_mps: PositiveFloat = Field(0.5, le=10.0, description="Saturation of the commanded forward speed [m/s].")
    omega_max_radps: PositiveFloat = Field(3.0, le=50.0, description="Saturation of the commanded turn rate [rad/s].")
    watchdog_s: PositiveFloat = Field(0.5, le=60.0, description="No fresh command for this long [s] and the firmware stops the motors (the thesis's 500 ms halt rule).")
    speed_filter_tau_s: PositiveFloat = Field(0.02, le=1.0, description="Time constant [s] of the low-pass filter on the encoder-count wheel speed the PI loop uses.")


class Encoder(_Frozen):
    """Quantised wheel-encoder counts, one encoder per side."""

    counts_per_m: PositiveFloat = Field(193.0 / FOOT_M, description="Encoder resolution [counts per metre of wheel travel]; default 193 counts per foot, the thesis's figure.")


class Gyro(_Frozen):
    """Z-axis rate gyro: truth + bias + white noise, bias drifting as a random walk."""

    bias_radps: float = Field(0.02, ge=-1.0, le=1.0, allow_inf_nan=False, description="Initial bias [rad/s] (the agent calibrates it while standing still).")
    noise_density_radps_rthz: NonNegFloat = Field(0.005, le=1.0, description="White-noise density [rad/s/sqrt(Hz)]; per-sample sigma is density * sqrt(physics.hz).")
    bias_walk_radps_rts: NonNegFloat = Field(1e-4, le=1.0, description="Bias random-walk intensity [rad/s/sqrt(s)].")


class Traction(_Frozen):
    """Tyre-ground contact, set on each wheel link."""

    lateral_friction: PositiveFloat = Field(1.0, le=5.0, description="Coulomb friction coefficient of the tyre [-].")
    anisotropic: tuple[float, float, float] = Field((1.0, 0.3, 1.0), description="Anisotropic friction scale in the wheel frame [rolling x, axle y, z] [-]: the reduced axle component lets a skid-steer robot scrub sideways and turn in place.")

    @field_validator("anisotropic", mode="before")
    @classmethod
    def _aniso(cls, v):
        vals = _numbers(v, 3, "[x, y, z] scale factors")
        if any(x <= 0 for x in vals):
            raise ValueError(f"expected positive scale factors, got {vals}")
        return tuple(vals)


class RobotModel(_Frozen):
    """Model parameters of one robot. Geometry and mass come from the URDF."""

    motor: Motor = Motor()
    firmware: Firmware = Firmware()
    encoder: Encoder = Encoder()
    gyro: Gyro = Gyro()
    traction: Traction = Traction()


class Kalman(_Frozen):
    """The agent's Kalman filter, the thesis's fusion of odometry, gyro and mocap: Q per 1 ms step, R per mocap update."""

    q_diag: tuple[float, float, float] = Field((1e-4, 1e-4, 1e-4), description="Process noise diagonal per 1 ms of prediction [m^2, m^2, rad^2] (the thesis's Q, off-diagonals 0.1 of it).")
    r_diag: tuple[float, float, float] = Field((1.0, 1.0, 1.0), description="Mocap measurement noise diagonal [m^2, m^2, rad^2] (the thesis's R, off-diagonals 0.1 of it): dead reckoning is trusted far more than the camera.")

    @field_validator("q_diag", "r_diag", mode="before")
    @classmethod
    def _diag(cls, v):
        return _variances(v, 3, "[x, y, yaw] variances")


class MocapGate(_Frozen):
    """How the agent's estimator screens its own mocap poses (see testbed/estimation/fusion.py)."""

    chi2: float | None = Field(16.27, gt=0, allow_inf_nan=False, description="Reject a pose whose normalised innovation squared exceeds this [-] (default: the 99.9 % point of chi-square with 3 degrees of freedom); null turns the gate off (the thesis's filter).")
    sigma_m: PositiveFloat = Field(0.01, le=10, description="The mocap's accuracy per position axis [m], in the gate's covariance.")
    sigma_rad: PositiveFloat = Field(0.02, le=3.2, description="The mocap's accuracy in yaw [rad].")
    drift_m: PositiveFloat = Field(0.05, le=10, description="Odometry drift [m/sqrt(s)] that widens the gate with the time since the newest accepted pose.")
    drift_rad: PositiveFloat = Field(0.05, le=10, description="Odometry heading drift [rad/sqrt(s)].")
    latency_s: float = Field(0.05, ge=0, le=5, allow_inf_nan=False, description="Mocap latency [s] the gate allows for: the robot's motion at its current speed and turn rate over this time widens the gate.")
    relock_after: int | None = Field(50, ge=1, le=1000000, description="Consecutive rejected poses after which the lock is lost: the robot halts until it relocks; null: never.")
    relock_frames: int = Field(10, ge=1, le=100000, description="Consecutive mutually consistent poses that re-initialise a lost estimate.")
    relock_step_m: PositiveFloat = Field(0.05, le=10, description="Largest position change between consecutive poses counted as consistent [m].")
    relock_step_rad: PositiveFloat = Field(0.1, le=3.2, description="Largest yaw change between consecutive poses counted as consistent [rad].")


class Agent(_Frozen):
    """The controller process of a robot (drive: agent or external)."""

    controller: str = Field("idle", description="Controller plug-in: a built-in name, 'waypoint' (PI go-to-point, thesis xy_control), 'coverage' (the thesis's safe coverage control with avoidance and proximity), 'slam' (active EKF-SLAM: the planner's turn rate at the slam block's speed; its parameters are the slam block's) or 'idle'; a name an installed package registers in the entry-point group `testbed.controllers`; or an import path `module:Class` (a testbed.plugin.Controller subclass, imported with python_path in front of sys.path).")
    params: dict = Field(default_factory=dict, description="The controller's parameters, validated against its class's Params. waypoint: exactly one of `waypoints` [[x, y], ...] [m] (with `cycle`) or `region` [x_min, x_max, y_min, y_max] [m] (random waypoints), plus gains (`v_max_mps`, `k_p_per_s`, ...). coverage: the coverage controller parameters (table below the scenario reference). Sensor robots of a tracking run: `goals: messages`. `testbed schema --plugin NAME` prints any plug-in's table.")
    estimator: str = Field("thesis_kalman", description="Estimator plug-in: 'thesis_kalman' (the thesis's Kalman fusion of odometry, gyro and mocap, tuned by kalman, mocap_gate, settle_s, yaw_gate_rad and halt_after_s below), a name of the entry-point group `testbed.estimators`, or an import path `module:Class` (a testbed.plugin.Estimator subclass).")
    estimator_params: dict = Field(default_factory=dict, description="The estimator's parameters, validated against its class's Params (thesis_kalman takes none: its parameters are the fields of this block).")
    host: str = Field("127.0.0.1", description="Address the agent listens on (for external: where the outside program listens).")
    port: int = Field(0, ge=0, le=65535, description="UDP port the agent listens on; 0 picks a free one (an external agent needs a fixed one, unless the run starts its program: agent.command).")
    command: tuple[str, ...] = Field((), description="drive: external only: the outside program the run starts once endpoints.json is written (argv; `{python}` stands for the Python running the testbed), with TESTBED_RUN_DIR, TESTBED_ROBOT_ID and TESTBED_ROBOT_INDEX in its environment and python_path in front of its PYTHONPATH; output to `DIR/external-<id>.log`, stopped when the run ends. Empty: the program is started by someone else.")
    command_dir: str | None = Field(None, description="Working directory of `command`; in a scenario file relative to its folder, default that folder (the resolved scenario holds it absolute).")
    settle_s: float = Field(2.0, gt=0, le=60, allow_inf_nan=False, description="Gyro-zero calibration at the start [s]: the robot stands still and the estimate follows the mocap (thesis: 6 s).")
    halt_after_s: PositiveFloat = Field(0.5, le=10, description="Halt when the newest accepted mocap pose is older than this [s] (thesis: 500 ms after the last packet; here a stream of rejected or untracked poses counts as stale too).")
    yaw_gate_rad: PositiveFloat = Field(0.25, le=3.2, description="Reject (and count) a mocap yaw further than this from the estimate [rad].")
    share_hz: float = Field(10.0, gt=0, le=1000, allow_inf_nan=False, description="Rate [Hz] at which the agent sends its estimate (STATE) to every peer that uses it (coverage controllers, a fusion centre, outside programs); at most physics.control_hz. Every datagram wakes a process, and peers also see each other in every mocap frame.")
    kalman: Kalman = Kalman()
    mocap_gate: MocapGate = MocapGate()

    _classes: tuple = PrivateAttr(default=(None, None, None, None))

    @model_validator(mode="after")
    def _plugins(self):
        # Resolve and check both plug-ins now, so a typo fails at load, not mid-run; every
        # problem under its scenario name.
        from ..plugin import Controller, Estimator
        from ..plugin.loading import PluginError, load_class, validate_params
        found, out = [], []
        for key, pkey, kind, name, data in (("controller", "params", Controller, self.controller, self.params),
                                            ("estimator", "estimator_params", Estimator, self.estimator, self.estimator_params)):
            try:
                cls = load_class(name, kind)
            except PluginError as exc:
                found.append((key, str(exc)))
                out += [None, None]
                continue
            value, problems = validate_params(cls, dict(data))
            found += [(pkey + (loc if loc.startswith("[") else f".{loc}" if loc else ""), msg) for loc, msg in problems]
            out += [cls, value]
        if found:
            raise problems_error(found)
        self._classes = tuple(out)
        return self

    @property
    def controller_class(self) -> type:
        """The controller's plug-in class (testbed.plugin.Controller)."""
        return self._classes[0]

    @property
    def controller_params(self):
        """The controller's validated parameters (an instance of its Params, or None)."""
        return self._classes[1]

    @property
    def estimator_class(self) -> type:
        return self._classes[2]

    @property
    def estimator_params_value(self):
        return self._classes[3]

    @property
    def kind(self) -> str:
        """The controller's installed name (``waypoint`` also for ``testbed.control.waypoint:Waypoint``),
        else its import path: what the run's built-in wiring (coverage, slam, tracking) looks at."""
        from ..plugin.loading import installed_name
        return installed_name(self.controller)


class Sensing(_Frozen):
    """A robot's sensing function for coverage (thesis eq. 10): S(p) = M / R^4 max(0, R^2 - p)^2."""

    peak: PositiveFloat = Field(12.0, le=1e6, description="M, the sensing peak [coverage units per s] (thesis 12; 1/5 for Experiment 4's wide robot).")
    radius_m: PositiveFloat = Field(0.25, le=100, description="R, the sensing radius [m] (thesis 0.25, matching the footprint; 5 sqrt(2) for Experiment 4's robot 1).")


class Coverage(_Frozen):
    """The covered domain and how coverage is measured and recorded (thesis ch. 3 and 5)."""

    enabled: bool = Field(False, description="Accumulate the global coverage map from the true poses, record heat maps, distances and the coverage error, and write summary.png.")
    cells: int = Field(160, ge=2, le=2000, description="Grid nodes per side over the arena (thesis 160; node spacing = arena width / cells).")
    c_star: PositiveFloat = Field(40.0, le=1e9, description="C*, the desired coverage level [coverage units] (thesis 40).")
    satisfactory_error: float = Field(0.001, gt=0, lt=1, description="Coverage error counted as 'satisfactory coverage' (thesis 0.001); metrics report when it was first reached.")
    error_normaliser: Literal["grid", "arena"] = Field("grid", description="What the coverage error divides by, times C*^3: grid, the trapezoid area of the grid's nodes (an empty map is at e = 1); arena, the arena's area, as the thesis DSP code (C^3 size^2; its empty map is at e = 0.9875 on the thesis grid).")
    record_every_s: PositiveFloat = Field(2.0, le=3600, description="Sim time between heat-map images in the recording [s]; maps are quantised to 8 bits (grey PNG, 0 = empty, 255 = C*), so a 500 s run stays small.")


class LinkFaultCfg(_Frozen):
    """From start_s the robot's mocap packets stop arriving (the thesis's Experiment 5)."""

    robot: str = Field(description="Robot id whose mocap link breaks.")
    start_s: NonNegFloat
    end_s: float = Field(math.inf, description="When the link comes back [s]; default never.")


class StallCfg(_Frozen):
    """The whole mocap stream stops between start_s and end_s."""

    start_s: NonNegFloat
    end_s: PositiveFloat


class CorruptionCfg(_Frozen):
    """Wrong poses in the mocap stream between start_s and end_s (capture time), to test the receivers."""

    kind: Literal["outlier", "swap", "offset"] = Field(description="outlier: one robot reported at `pose`; swap: two robots exchange poses; offset: every pose shifted by `offset_m` (the mocap origin moved).")
    start_s: NonNegFloat
    end_s: float = Field(math.inf, description="When the stream is right again [s]; default never.")
    robots: tuple[str, ...] = Field((), description="Robot ids: one for an outlier, two for a swap, none for an offset.")
    pose: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="The outlier's pose [x_m, y_m, yaw_rad] in the mocap frame (finite; e.g. [1e30, 0, 0]).")
    offset_m: tuple[float, float] = Field((0.0, 0.0), description="The offset [dx, dy] in the mocap frame [m].")

    @field_validator("pose", mode="before")
    @classmethod
    def _pose(cls, v):
        return tuple(_numbers(v, 3, "[x_m, y_m, yaw_rad]"))

    @field_validator("offset_m", mode="before")
    @classmethod
    def _offset(cls, v):
        return tuple(_numbers(v, 2, "[dx, dy]"))

    @model_validator(mode="after")
    def _shape(self):
        need = {"outlier": 1, "swap": 2, "offset": 0}[self.kind]
        if len(self.robots) != need:
            raise ValueError(f"a {self.kind} names {need} robot(s) in `robots`, got {list(self.robots)}")
        if not self.end_s > self.start_s:
            raise ValueError(f"end_s ({self.end_s}) must be after start_s ({self.start_s})")
        return self


class Camera(_Frozen):
    """Overhead pinhole camera looking straight down at the arena centre."""

    height_m: PositiveFloat = Field(4.0, le=100, description="Camera height above the ground [m].")
    hfov_deg: float = Field(80.0, gt=1, lt=179, description="Horizontal (and vertical) field of view [deg]; with the height it sets the tracking area.")
    resolution_px: int = Field(2048, ge=64, le=16384, description="Image width and height [px].")
    pixel_noise_px: NonNegFloat = Field(0.3, le=50, description="Gaussian corner-detection noise [px].")
    quantisation_px: NonNegFloat = Field(1.0, le=50, description="Corner positions are rounded to this grid [px]; 0 disables.")
    plate_side_m: PositiveFloat = Field(0.2, le=5, description="Side of the square fiducial plate the camera tracks on each robot [m] (the thesis robot's: 0.2 m; scenarios/robotarium/base.yaml sets the GRITSbot's 0.08 m).")
    plate_height_m: NonNegFloat = Field(0.15, le=50, description="Height of that plate above the floor [m], below the camera.")


class NatNet(_Frozen):
    """A NatNet stream served by the mocap process beside the thesis packets, as OptiTrack Motive serves it (docs/protocol.md section 8): each robot a rigid body (id = robot index + 1, name = robot id)."""

    enabled: bool = Field(False, description="Serve NatNet (command port and frames of data) from the mocap process.")
    host: str = Field("127.0.0.1", description="Address the command and data ports bind (loopback unless you mean otherwise; NatNet has no authentication).")
    command_port: int = Field(0, ge=0, le=65535, description="UDP command port (Motive: 1510); 0 picks a free one, written to DIR/endpoints.json.")
    data_port: int = Field(0, ge=0, le=65535, description="UDP port frames are sent from, and the multicast group's port (Motive: 1511); 0 picks a free one, written to DIR/endpoints.json.")
    multicast_group: str | None = Field(None, description="Also multicast every frame to this IPv4 group on the data port (Motive's default 239.255.42.99); null: unicast only, to the clients that connected.")
    version: Literal["3.0", "3.1", "4.0", "4.1"] = Field("3.1", description="NatNet bitstream version streamed; a unicast client may ask for another of these with the command 'Bitstream,X.Y'.")
    up_axis: Literal["y", "z"] = Field("y", description="Up axis of the streamed frame: y (Motive's default: position (x, height, -y) of the mocap frame) or z (x, y, height).")
    units: Literal["m", "mm"] = Field("m", description="Position units streamed: metres (Motive's default) or millimetres.")
    client_timeout_s: PositiveFloat = Field(10.0, le=3600, description="A unicast client not heard from (requests, keep-alives) for this long [s] gets no more frames.")
    max_clients: int = Field(16, ge=1, le=1024, description="Most unicast clients served at once; more connect requests are refused (counted).")

    @field_validator("version", mode="before")
    @classmethod
    def _version(cls, v):
        # YAML reads an unquoted 3.1 as a number: take it as the version it spells.
        return str(v) if isinstance(v, float) else v

    @field_validator("multicast_group")
    @classmethod
    def _group(cls, v):
        if v is None:
            return v
        import ipaddress
        try:
            ok = ipaddress.IPv4Address(v).is_multicast
        except ValueError:
            ok = False
        if not ok:
            raise ValueError(f"expected an IPv4 multicast address (224.0.0.0/4), got {v!r}")
        return v


class Mocap(_Frozen):
    """The simulated motion-capture system: one frame per control tick (physics.control_hz)."""

    camera: Camera = Camera()
    origin_in_arena_m: tuple[float, float] | None = Field(None, description="Where the mocap frame's origin lies in the arena frame [m]; default the arena centre.")
    rotation_rad: float = Field(0.0, ge=-math.pi, le=math.pi, description="Rotation of the mocap frame in the arena frame [rad].")
    flip_y: bool = Field(False, description="Mocap y axis flipped relative to the arena's (the thesis's OptiTrack setup).")
    latency_frames: int = Field(0, ge=0, le=100, description="Whole frames between capture and publication.")
    frame_dropout_prob: float = Field(0.0, ge=0, le=1, description="Probability a whole frame is lost.")
    trackable_dropout_prob: float = Field(0.0, ge=0, le=1, description="Probability one robot is missing (NaN) from a frame.")
    link_faults: tuple[LinkFaultCfg, ...] = ()
    stalls: tuple[StallCfg, ...] = ()
    corruptions: tuple[CorruptionCfg, ...] = Field((), description="Windows of wrong poses (outliers, marker swaps, a moved origin), to test how the agents cope.")
    extra_destinations: tuple[str, ...] = Field((), description="Extra 'host:port' listeners that receive every robot's packets.")
    port: int = Field(0, ge=0, le=65535, description="UDP port of the mocap process; 0 picks a free one.")
    natnet: NatNet = Field(default_factory=NatNet, description="A NatNet (OptiTrack Motive) stream of the same frames, for the tools a lab already runs.")

    @field_validator("origin_in_arena_m", mode="before")
    @classmethod
    def _origin(cls, v):
        return None if v is None else tuple(_numbers(v, 2, "[x, y]"))

    @field_validator("extra_destinations")
    @classmethod
    def _dest(cls, v):
        for d in v:
            host, _, port = d.rpartition(":")
            if not host or not port.isdigit() or not 0 < int(port) < 65536:
                raise ValueError(f"expected 'host:port', got {d!r}")
        return v


class Signing(_Frozen):
    """Authenticated datagrams (docs/protocol.md section 3.1), modelled on MAVLink 2 signing: every datagram of the run carries a truncated HMAC-SHA256, its sender, the run id and a timestamp; unsigned, forged and replayed ones are dropped and counted."""

    enabled: bool = Field(False, description="Sign every datagram of the run and require signatures (outside programs must sign too).")
    key: Literal["run", "env"] = Field("run", description="run: a fresh random 32-byte key per run, written (hex, owner-only) to DIR/signing.key for outside programs; env: the key in hex from the environment variable key_env, for outside programs that must know it before the run.")
    key_env: str = Field("TESTBED_SIGNING_KEY", pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", description="Environment variable holding the key (hex, at least 16 bytes) when key is env.")
    replay_window_s: PositiveFloat = Field(DEFAULT_WINDOW_S, le=3600, description="A sender's first signed datagram may be at most this old [s] (the hosts' clocks must agree to within it); after that each must be newer than the last.")


class Runtime(_Frozen):
    """How the processes run and talk (used when any robot has drive: agent or external)."""

    clock: Literal["lockstep", "realtime"] = Field("lockstep", description="lockstep: the simulator is the master clock and waits (bounded) for every command, reproducible and faster than real time; realtime: every process paces itself on the wall clock.")
    transport: Literal["udp", "inprocess"] = Field("udp", description="udp: every agent and the mocap a process of its own, over UDP (docs/protocol.md; the only mode for outside programs and hardware in the loop); inprocess: the same agent and mocap code inside the simulator's process, the same datagrams through in-memory queues, bit-identical to a udp lockstep run and cheaper (no processes, no wake-ups): for sweeps and CI. Needs clock lockstep, no external robots, no mocap.extra_destinations or NatNet, no signing.")
    host: str = Field("127.0.0.1", description="Address the simulator, mocap and recorder bind (loopback unless you mean otherwise; 0.0.0.0 binds every interface and needs signing or allow_unsigned_exposure).")
    sim_port: int = Field(0, ge=0, le=65535, description="UDP port of the simulator; 0 picks a free one.")
    recorder_port: int = Field(0, ge=0, le=65535, description="UDP port of the recorder; 0 picks a free one.")
    tick_timeout_s: PositiveFloat = Field(5.0, le=60, description="Lockstep: longest wall-clock wait for a tick's mocap frame and commands [s]; a missing command is a deadline miss, and the run is then no longer reproducible. Generous on purpose: a loaded machine can leave a process unscheduled for a second or more, and a dead process is detected at once anyway.")
    silent_after_misses: int = Field(4, ge=1, le=100000, description="Lockstep: after this many consecutive deadline misses a process is treated as silent and no longer waited for (it is waited for again once it answers); with tick_timeout_s, how long a hung process stalls the run (20 s by default).")
    child_nice: int = Field(19, ge=0, le=19, description="Lockstep over UDP: once set up, each spawned agent and the mocap lower their own scheduling priority by this much (nice), so that an agent woken by its SENSOR runs beside the simulator instead of preempting it: the simulator's tick is the run's critical path (docs/performance.md: what it buys). On a machine busy with other work the agents then get the CPU last and the run goes slower (the results do not change); 0 keeps every process equal. Realtime runs keep it 0: each process meets its own deadlines.")
    startup_timeout_s: PositiveFloat = Field(30.0, le=600, description="Longest wait for a spawned process to say HELLO, from its own spawn [s]. A large run spawns its processes in waves of at most twice the CPU count, as earlier ones say HELLO (forty importing at once on two cores would all be late).")
    external_wait_s: PositiveFloat = Field(60.0, le=3600, description="Longest wait for external agents to say HELLO [s].")
    sim_silent_s: PositiveFloat = Field(30.0, le=3600, description="A spawned agent or mocap that hears nothing from the simulator for this long [s] of wall time (after START; before it, this plus both start-up waits) stops its robot and exits.")
    signing: Signing = Field(default_factory=Signing, description="Message authentication.")
    allow_unsigned_exposure: bool = Field(False, description="Allow a host other than loopback without signing (anyone on the network could then drive the robots).")


class TrackingSensor(_Frozen):
    """A sensor robot's target sensor and motion limits for active tracking (Zhou & Roumeliotis)."""

    measures: Literal["distance_bearing", "distance", "bearing"] = Field("distance_bearing", description="What the sensor measures of the target: distance and bearing, distance only or bearing only.")
    sigma_d_m: PositiveFloat = Field(0.05, le=100, description="Distance noise standard deviation [m] (paper's robot experiment 0.05).")
    sigma_theta_rad: PositiveFloat = Field(0.05, le=3.2, description="Bearing noise standard deviation [rad] (paper 0.05).")
    range_m: float = Field(math.inf, gt=0, description="Sensing range [m]: beyond it the sensor does not detect the target; default unlimited (as in the paper).")
    rho_m: PositiveFloat = Field(1.0, le=100, description="rho, the minimum distance to keep from the target [m] (paper 1 m).")
    rho_margin_sigmas: float = Field(3.0, ge=0, le=100, description="The planner keeps rho about the predicted target, which the true one is not: the keep-out grows by this many standard deviations of the prediction's position (its largest axis), as the paper's footnote asks; 0: rho alone (the paper's planner).")
    rho_margin_lag: bool = Field(True, description="The keep-out also grows by how far the sensor robot still was from its last goal when the next plan is made (the robots lag their goals); false: not.")
    v_max_mps: PositiveFloat = Field(0.12, le=5, description="Speed limit of the sensor robot [m/s] (paper 0.12): the planner's step is v_max * tracking.period_s and the waypoint controller drives at most this fast.")


class Tracking(_Frozen):
    """Active target tracking on the full stack (paper section VII): the simulator measures, one agent fuses and plans."""

    enabled: bool = Field(False, description="Synthesise target measurements and run the fusion centre (EKF + planner).")
    target: str | None = Field(None, description="Id of the tracked robot (role: target); default the only robot with role target.")
    fusion: str | None = Field(None, description="Id of the sensor robot whose agent is the fusion centre; default the first sensor robot.")
    period_s: PositiveFloat = Field(0.5, le=60, description="delta t [s]: measurement, EKF update and planning period (paper 0.5 s); a multiple of the control period.")
    q: PositiveFloat = Field(1e-3, le=1e6, description="Acceleration noise intensity of the constant-velocity target model [m^2/s^3].")
    x0: tuple[float, float, float, float] = Field((0.0, 0.0, 0.0, 0.0), description="Initial estimate [x, y, vx, vy] of the target, arena frame [m, m, m/s, m/s].")
    p0_diag: tuple[float, float, float, float] = Field((1.0, 1.0, 0.04, 0.04), description="Initial covariance diagonal [m^2, m^2, m^2/s^2, m^2/s^2].")
    method: Literal["gsr", "gbes", "gdc", "rm"] = Field("gsr", description="Planner: Gauss-Seidel relaxation (paper), or the baselines exhaustive grid search, gradient descent, random motion.")

    @field_validator("x0", mode="before")
    @classmethod
    def _x0(cls, v):
        return tuple(_numbers(v, 4, "[x, y, vx, vy]"))

    @field_validator("p0_diag", mode="before")
    @classmethod
    def _p0(cls, v):
        return _variances(v, 4, "[var_x, var_y, var_vx, var_vy] variances")


class Beacon(_Frozen):
    """A point beacon for active SLAM: a thin post in the world, seen by the SLAM robot's range-bearing sensor (visual only: it does not collide)."""

    id: SafeName = Field(description="Unique beacon name, used in recordings and metrics (letters, digits, '_', '-', '.'); on the wire a beacon is its position in this list.")
    position_m: tuple[float, float] = Field(description="Position [x, y] in the arena frame [m].")

    @field_validator("position_m", mode="before")
    @classmethod
    def _pos(cls, v):
        return tuple(_numbers(v, 2, "[x, y]"))


class Slam(_Frozen):
    """Active EKF-SLAM on the full stack (multi-step look-ahead planning, the third source): every period_s the simulator measures range and bearing to every beacon from the SLAM robot's true pose (BEACONS datagrams); its agent runs EKF-SLAM on its wheel odometry, gyro and those measurements (no mocap) and its planner picks the next turn rate."""

    enabled: bool = Field(False, description="Measure the beacons and send them to the SLAM robot's agent (the robot whose agent.controller is slam); score its estimate and write summary.png.")
    beacons: tuple[Beacon, ...] = Field((), description="The beacons (at most 32).")
    sigma_range_m: PositiveFloat = Field(0.25, le=100, description="Range noise standard deviation [m]; much larger than the bearing's ('near bearing-only', as in the paper; 0.5 m in tools/reproduce_slam.py's world of twice the size).")
    sigma_bearing_rad: PositiveFloat = Field(round(math.radians(1.0), 6), le=3.2, description="Bearing noise standard deviation [rad] (1 degree).")
    max_range_m: float = Field(math.inf, gt=0, description="Beacons farther than this are not measured [m]; default unlimited (as in the paper).")
    min_range_m: NonNegFloat = Field(0.5, le=100, description="Beacons closer than this are not measured [m]: the bearing's Jacobian grows as 1/r and breaks the EKF's linearisation right by a beacon (1 m in tools/reproduce_slam.py's world of twice the size).")
    fov_rad: float = Field(2 * math.pi, gt=0, le=2 * math.pi + 1e-9, allow_inf_nan=False, description="Full width of the sensor's field of view, centred on the heading [rad]; default all around (as in the paper).")
    period_s: PositiveFloat = Field(1.0, le=60, description="T [s]: the beacon measurement, EKF update and planning period; a whole number of control periods. The planner's step is one period.")
    speed_mps: PositiveFloat = Field(0.25, le=5, description="v, the fixed forward speed [m/s] (at most the firmware's v_max_mps).")
    planner: Literal["circle", "greedy", "multistep"] = Field("multistep", description="circle: fixed turn rate; greedy: one-step look-ahead; multistep: the paper's N-step look-ahead (shrinking horizon, receding horizon_steps).")
    turn_rates_radps: tuple[float, ...] = Field((-0.3, 0.0, 0.3), description="The control set Gamma of turn rates [rad/s] the planners choose from (the paper's Ctr column: 3 with 3 beacons, 7 with 7); distinct.")
    circle_turn_rate_radps: float = Field(0.125, ge=-3, le=3, allow_inf_nan=False, description="The circle planner's turn rate [rad/s] (radius speed_mps / this).")
    horizon_steps: int | None = Field(6, ge=1, le=64, description="N0, the multistep planner's receding horizon [periods]; it shrinks over the last N0 periods of the run; null: always to the end of the run (the pure shrinking horizon N, for short runs only: |Gamma|^N sequences).")
    sigma_speed_mps: PositiveFloat = Field(0.025, le=10, description="Odometry speed noise the filter and planner assume, per period T [m/s] (the filter's per-tick noise is scaled so that a period's variance is this one's).")
    sigma_turn_rate_radps: PositiveFloat = Field(0.02, le=10, description="Odometry turn-rate noise the filter and planner assume, per period T [rad/s]; it covers the gyro's white noise and the bias left after its calibration.")
    pose_var0: tuple[float, float, float] = Field((1e-4, 1e-4, 1e-5), description="Prior pose variances [m^2, m^2, rad^2] about the robot's known start pose (robots[].pose).")
    k_heading_per_s: NonNegFloat = Field(2.0, le=100, description="Controller: turn rate per radian of heading error against the plan's heading (gamma t from the heading at the period's start) [1/s], on top of gamma itself, so the robot turns as planned although the firmware turns 85-94 % of a command.")

    @field_validator("turn_rates_radps", mode="before")
    @classmethod
    def _rates(cls, v):
        if not isinstance(v, (list, tuple)) or not v:
            raise ValueError(f"expected a non-empty list of turn rates, got {v!r}")
        vals = _numbers(v, len(v), "a list of turn rates")
        if len(set(vals)) != len(vals):
            raise ValueError(f"expected distinct turn rates, got {vals}")
        if any(abs(x) > 3.0 for x in vals):
            raise ValueError(f"expected turn rates within [-3, 3] rad/s, got {vals}")
        return tuple(vals)

    @field_validator("pose_var0", mode="before")
    @classmethod
    def _var0(cls, v):
        return _variances(v, 3, "[var_x, var_y, var_yaw] variances")

    @model_validator(mode="after")
    def _ranges(self):
        if self.min_range_m >= self.max_range_m:
            raise ValueError(f"min_range_m ({self.min_range_m}) must be below max_range_m ({self.max_range_m})")
        if len(self.beacons) > 32:
            raise ValueError(f"at most 32 beacons, got {len(self.beacons)}")
        return self


class ScriptSegment(_Frozen):
    """One open-loop segment: hold (v, omega) for duration_s."""

    duration_s: PositiveFloat
    v_mps: float = Field(allow_inf_nan=False)
    omega_radps: float = Field(allow_inf_nan=False)


class Robot(_Frozen):
    """One robot in the world."""

    id: SafeName = Field(description="Unique robot name (e.g. r0), used in recordings, metrics and --set paths (letters, digits, '_', '-', '.').")
    urdf: Literal["robot", "target", "gritsbot"] = Field("robot", description="Which model from assets/urdf: 'robot' or 'target' (the four-wheel skid-steer thesis robot; same dynamics, looks different), or 'gritsbot' (a Robotarium-class two-wheel differential-drive robot, 0.11 m across, 0.3 kg; scenarios/robotarium/base.yaml holds its robot_model). A scenario's robots share one drive train: gritsbot does not mix with robot or target.")
    role: Literal["robot", "target", "sensor"] = Field("robot", description="What the robot is for: a plain robot, a tracked target, or a sensor robot.")
    pose: tuple[float, float, float] = Field(description="Initial pose [x, y, yaw] in the arena frame [m, m, rad].")
    drive: Literal["script", "idle", "agent", "external"] = Field("script", description="What commands the robot: 'script' (open-loop (duration, v, omega) segments inside the simulator, e.g. for calibration runs; zero command after the last), 'idle' (zero command), 'agent' (a spawned agent process: Kalman fusion + controller over UDP) or 'external' (an outside program speaking docs/protocol.md).")
    script: tuple[ScriptSegment, ...] = Field((), description="Segments for drive: script, each [duration_s, v_mps, omega_radps] or a mapping with those keys.")
    model: RobotModel = Field(RobotModel(), description="Model parameters; merged key by key over the scenario's robot_model.")
    agent: Agent = Field(Agent(), description="The agent process, for drive: agent or external.")
    sensing: Sensing = Field(Sensing(), description="The robot's coverage sensing (used by coverage controllers and the global coverage map).")
    tracking: TrackingSensor = Field(TrackingSensor(), description="The target sensor and limits of a sensor robot (role: sensor) in a tracking run.")

    @field_validator("pose", mode="before")
    @classmethod
    def _pose(cls, v):
        return tuple(_numbers(v, 3, "[x, y, yaw]"))

    @field_validator("script", mode="before")
    @classmethod
    def _script(cls, v):
        if not isinstance(v, (list, tuple)):
            raise ValueError(f"expected a list of [duration_s, v_mps, omega_radps] segments, got {type(v).__name__}")
        out = []
        for k, seg in enumerate(v):
            if isinstance(seg, (list, tuple)):
                try:
                    d, lin, ang = _numbers(seg, 3, "[duration_s, v_mps, omega_radps]")
                except ValueError as exc:
                    raise ValueError(f"segment {k}: {exc}") from None
                seg = {"duration_s": d, "v_mps": lin, "omega_radps": ang}
            out.append(seg)
        return out


class Outputs(_Frozen):
    """What a run writes into its output directory."""

    recording: bool = Field(True, description="Write recording.rrd (Rerun).")
    record_hz: float = Field(50.0, gt=0, le=1000, allow_inf_nan=False, description="Rate [Hz] at which poses and time series are logged; at most physics.control_hz.")
    flush_every_s: PositiveFloat = Field(5.0, le=60.0, description="Sim time [s] between batched writes to the recording: each Rerun call and each chunk it makes has a fixed cost, so bigger batches make smaller files and faster runs; Ctrl-C still writes everything, a hard crash loses at most this much (`testbed recover DIR` then makes the file whole).")


class Expectation(_Frozen):
    """One check on the run's outcome (`testbed run` evaluates it at the end; `testbed test` runs every scenario that has some)."""

    metric: str = Field(description="Path of a metric in metrics.json (`coverage.final_coverage_error`), `*` matching one segment (`robots.*.contacts`: every robot; a list compares by its length), or a time series (`series.coverage.error`, `series.robots.*.speed_mps`; the list is in docs/ci.md).")
    op: Literal["<", "<=", ">", ">=", "==", "!="] = Field(description="Comparison of the measured value with `value`.")
    value: float | bool | str | None = Field(description="The bound (a number, true/false, a string, or null: a metric that can be absent, e.g. `time_to_satisfactory_s == null`).")
    after_s: NonNegFloat | None = Field(None, description="Time series only: the window starts here [s sim time].")
    before_s: NonNegFloat | None = Field(None, description="Time series only: the window ends here [s sim time].")
    when: Literal["always", "eventually"] = Field("always", description="Time series only: the comparison holds at every sample of the window, or at some sample.")
    message: str = Field("", description="What the check means, shown with its result.")

    @model_validator(mode="after")
    def _window(self):
        series = self.metric.startswith("series.")
        if not series and (self.after_s is not None or self.before_s is not None or self.when != "always"):
            raise ValueError(f"after_s, before_s and when apply to time series (series.*) only, not to {self.metric!r}")
        if self.after_s is not None and self.before_s is not None and self.before_s <= self.after_s:
            raise ValueError(f"before_s ({self.before_s}) must be after after_s ({self.after_s})")
        if series and (isinstance(self.value, (bool, str)) or self.value is None):
            raise ValueError(f"a time series is compared with a number, got {self.value!r}")
        if isinstance(self.value, (bool, str)) or self.value is None:
            if self.op not in ("==", "!="):
                raise ValueError(f"{self.value!r} can only be compared with == or !=, not {self.op}")
        elif not math.isfinite(self.value):
            raise ValueError(f"expected a finite bound, got {self.value!r}")
        return self


class Scenario(_Frozen):
    """A complete, validated scenario: everything needed to rerun it exactly."""

    name: SafeName = Field("scenario", description="Scenario name, used as the recording's application id and the default output folder `runs/<name>` (letters, digits, '_', '-', '.').")
    description: str = Field("", description="Free text.")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="Seed of every random source (sensor noise, faults); same seed, same run.")
    duration_s: PositiveFloat = Field(20.0, le=1e6, description="Simulated time to run [s].")
    physics: Physics = Physics()
    arena: Arena = Arena()
    obstacles: tuple[Obstacle, ...] = ()
    robot_model: RobotModel = Field(RobotModel(), description="Default model parameters for every robot; a robot's own `model` overrides them key by key.")
    robots: tuple[Robot, ...] = Field(description="The robots (at least one).")
    runtime: Runtime = Runtime()
    mocap: Mocap = Mocap()
    coverage: Coverage = Coverage()
    tracking: Tracking = Tracking()
    slam: Slam = Slam()
    outputs: Outputs = Outputs()
    python_path: tuple[str, ...] = Field((), description="Folders put in front of sys.path to import plug-ins named by import path (agent.controller: module:Class), in this process and in every agent process. In a scenario file, relative to the file's folder; when the key is absent and a robot names a plug-in by import path, the file's own folder. The resolved scenario holds them as absolute paths.")
    expect: tuple[Expectation, ...] = Field((), description="What the run must show: checks on metrics.json and the run's time series, evaluated at the end of `testbed run` (a failed one exits 5) and by `testbed test`.")

    @model_validator(mode="before")
    @classmethod
    def _merge_robot_models(cls, data):
        return merge_robot_models(data)

    @model_validator(mode="after")
    def _consistent(self):
        from .checks import Parts, problems
        found = problems(Parts.of(self))
        if not found:
            from .plugins import construction_problems, scalar_problems
            found = scalar_problems(self) + construction_problems(self)
        if not found:
            from ..expectations.catalogue import expectation_problems
            found = expectation_problems(self)
        if found:
            raise problems_error(found)
        return self

    @property
    def heatmap_every_ticks(self) -> int:
        """Control ticks between coverage maps in the recording (global and per robot)."""
        return max(1, round(self.coverage.record_every_s * self.physics.control_hz))

    @property
    def target_index(self) -> int:
        """Index of the tracked robot (tracking enabled)."""
        tr = self.tracking
        return next(k for k, r in enumerate(self.robots) if r.id == tr.target or tr.target is None and r.role == "target")

    @property
    def sensor_indices(self) -> list[int]:
        return [k for k, r in enumerate(self.robots) if r.role == "sensor"]

    @property
    def fusion_index(self) -> int:
        """Index of the fusion centre's robot (tracking enabled)."""
        s = self.sensor_indices
        return next((k for k in s if self.robots[k].id == self.tracking.fusion), s[0])

    @property
    def slam_index(self) -> int:
        """Index of the SLAM robot (slam enabled): the one whose agent runs the slam controller."""
        return next(k for k, r in enumerate(self.robots) if r.agent.kind == "slam")

    @property
    def distributed(self) -> bool:
        """True when some robot is driven by an agent process: the run is then the full stack."""
        return any(r.drive in ("agent", "external") for r in self.robots)

    @property
    def physics_dt_s(self) -> float:
        return 1.0 / self.physics.hz

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return self.physics.hz // self.physics.control_hz


def merge_robot_models(data):
    """A robot's `model` is a partial override of the shared robot_model, merged before
    validation so that a robot only states what differs (the thesis gives per-robot gains)."""
    if not isinstance(data, dict):
        return data
    base = data.get("robot_model", {})
    robots = data.get("robots")
    if isinstance(base, dict) and isinstance(robots, list):
        merged = []
        for r in robots:
            if isinstance(r, dict) and isinstance(r.get("model", {}), dict):
                r = {**r, "model": deep_merge(base, r.get("model", {}))}
            merged.append(r)
        data = {**data, "robots": merged}
    return data


def describe_error(err: dict) -> str:
    """A pydantic error in the words a scenario author reads (lists are lists, not tuples)."""
    kind = err["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind == "tuple_type":
        return f"expected a list, got {type(err.get('input')).__name__} {err.get('input')!r}"
    if kind == "dict_type":
        return f"expected a mapping, got {type(err.get('input')).__name__} {err.get('input')!r}"
    msg = err["msg"].removeprefix("Value error, ")
    if msg.startswith("Input should be "):
        msg = "expected " + msg.removeprefix("Input should be ")
    value = err.get("input")
    if kind != "value_error" and not isinstance(value, (dict, list, tuple)):
        msg += f", got {value!r}"
    return msg


def deep_merge(base: dict, override: dict) -> dict:
    """Return base with override merged in key by key (mappings recursively, the rest replaced)."""
    out = dict(base)
    for k, v in override.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out
