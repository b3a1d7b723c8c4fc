"""Write a run to a Rerun .rrd file, headless, in batches.

Each Rerun call costs far more than appending to a numpy buffer, so ticks are buffered and
sent as columns (`send_columns`) once per `outputs.flush_every_s` of sim time, and each flush
waits until its batch is in the file: a run killed outright keeps everything up to its last
flush. Its file lacks the footer that `close` writes; `testbed recover DIR` (recording.recover)
rewrites it into one that every Rerun tool reads.

The blueprint (the layout the viewer opens) has tabs: the run's figures first ("Coverage", the
thesis's five; "Tracking", the paper's; or "Arena"), then "Robots" (speed, yaw rate, wheels,
torques, commands, estimation error) and, with coverage, "Maps" (global and own maps). The arena
is seen from straight above; every plot spans the whole run (0 to duration_s, and a margin for
the last tick's label); the time panel
opens "following", i.e. at the end of the run. The viewer has no log axis, no colour-bar widget
and no orthographic camera (Rerun 0.41): log10 series, a colour scale drawn as a grid map with
labels, and a perspective eye fitted to the arena stand in for them.

What stays on screen is budgeted: the arena view shows every entity at the time cursor only
(latest-at: one pose, one estimate, one 3-sigma ellipse), except the paths, which are drawn
with their history from segments of `TRAIL_SEGMENT_S` (about a thousand rows per robot for a
500 s run, not one point per tick). One colour per robot (`robot_color`) is used everywhere,
and the same colours in summary.png: both take them from `palette`. A 3-sigma ellipse wider than
`ELLIPSE_MAX_ARENA_FRACTION` of the arena's shorter side is not drawn; the robot's name (or a
note at the estimate) gives its size instead.

Entity layout (timeline `sim_time`, seconds):
  world/arena                      arena outline (static); world/axes its metre ticks (static)
  world/obstacles                  cylinders (static)
  world/robots/<id>                Transform3D: true pose; children body (footprint box) and heading
  world/labels/<id>                the robot's name, below it (a label on the body took its colour)
  world/trajectories/<id>          LineStrips3D: the path, one segment per TRAIL_SEGMENT_S (each
                                   starts where the previous one ended; the view shows all past ones)
  world/trajectories/<id>/path     LineStrips3D of the whole path, logged at the end (not in views)
  world/markers/{start,end}        trajectory start (circle, static) and end (cross on a dark
                                   outline, wider than a robot, at the end)
  plots/speed/<id>                 forward speed [m/s]
  plots/yaw_rate/<id>              yaw rate [rad/s]
  plots/wheel_speed/<id>/{left,right}   side wheel speed [rad/s]
  plots/torque/<id>/{left,right}        side motor torque [N m]
With agents (the full stack), from their TELEMETRY:
  world/estimates/<id>             Kalman estimate (point) and its 3-sigma covariance ellipse
                                   (/ellipse: an empty row where it is beyond the arena's scale)
  world/notes/ellipses             what the rings are: the thesis filter's own covariance (static)
  world/mocap/<id>                 the pose the mocap reported and the agent accepted
  plots/command/<id>/{v,omega}     the command the agent sent [m/s, rad/s]
  plots/est_error/<id>             |estimate - truth| [m]
With coverage enabled:
  coverage/global                  global coverage heat map from the true poses (GridMap: 8-bit
                                   cells, 0 = empty, 255 = C*, first row at the top (largest y),
                                   placed on the arena, viridis colours), every coverage.record_every_s
  coverage/robots/<id>             each coverage robot's own map, as its agent knows it (merges
                                   included), from its COVERAGE_MAP datagrams; /frame its outline
  coverage/scale                   the colour scale (static), with /labels
  plots/coverage_error             normalised coverage error
  plots/coverage_error_log10       its decimal logarithm (the viewer has no log axis), with /satisfactory
  plots/robot_distances/<a>-<b>    robot-robot distance, with plots/robot_distances/level_{r,R,R_hat}
  plots/obstacle_distances/<a>-<o> robot-obstacle distance, with level_{r,R}
With tracking enabled, from the fusion centre's TRACK and GOAL datagrams (once per period):
  world/tracking/estimate          target estimate, with /ellipse its 3-sigma position ellipse
                                   (and /ellipse/note its size where it is not drawn)
  world/tracking/estimate_trail    the estimates so far, joined (one segment per estimate)
  world/tracking/goals/<id>        each sensor's planned next sensing location (a ring, above the bodies)
  plots/tracking/error             |estimate - true target position| [m]
  plots/tracking/trace             tr(P_pp) of the estimate [m^2], with /planned the plan's prediction
  plots/tracking/trace_log10       their decimal logarithms (the viewer has no log axis)
  plots/tracking/nees              e^T P_pp^-1 e (2 degrees of freedom), with /expected (2) and
                                   /band_low, /band_high (the 95 % interval of one sample)
  plots/tracking/distance/<id>     true sensor-target distance [m]; /rho (or /rho_<id>) the minimum
With slam enabled, from the SLAM robot's SLAM_ESTIMATE datagrams (once per mission step):
  world/slam/beacons               the true beacons: posts (static), labelled
  world/slam/estimate/beacons      the estimated beacons, with /ellipses their 3-sigma ellipses (/note: sizes not drawn)
  world/slam/estimate_trail        the estimated robot path (one segment per step)
  world/slam/dead_reckoning_trail  the same odometry's dead-reckoning path, dashed (`dashed`)
  world/slam/plan                  the planned horizon: the path the plan's turn rates lead to
  plots/slam/trace_per_state       tr(P)/M, with /planned the plan's prediction at its horizon's end
  plots/slam/trace_log10           their decimal logarithms
  plots/slam/error/{slam,dead_reckoning}  robot position error [m]; plots/slam/beacon_rms_error [m]
  plots/slam/nees_per_state        NEES / M (expected 1), with /expected
  plots/slam/plan_time_ms          the planner's wall time per step [ms]
Reference lines (levels, rho, NEES) are logged every `duration_s / REF_MARKS` of sim time, with
markers, so that they read as styled lines distinct from the data.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from . import palette
from .recover import hold_while_writing

TIMELINE = "sim_time"
PATH_MAX_POINTS = 5000
TRAIL_SEGMENT_S = 0.5      # sim time per path segment in the arena view
REF_MARKS = 25             # markers along a reference line over the run
# Plots run this much past the end of the run, so that the label of the last time tick is whole.
TIME_AXIS_MARGIN = 0.05
# A 3-sigma ellipse wider than this share of the arena's shorter side says nothing a glance can
# read (r3 of thesis experiment 1, out of the camera's view, reaches 17 m): it is not drawn, and
# the robot's name (or a note at the estimate) gives its size instead.
ELLIPSE_MAX_ARENA_FRACTION = 0.5
# A robot's name hangs below this point, this far below its centre (the viewer draws a label
# under its point): off its body and off the estimate drawn on it.
ROBOT_LABEL_OFFSET_M = 0.16
DASH_M = (0.12, 0.08)        # SLAM's dead reckoning: drawn and left out along the path [m]
NOTE_ROOM_M = 0.65           # above the arena, for the two lines of the note on the rings
GOAL_RING_M = 0.06           # a tracking sensor's goal: a ring of this radius
END_CROSS_M = 0.16           # half the arm of the end cross: wider than a robot, which ends on it
_RING = np.linspace(0.0, 2.0 * np.pi, 25)
ESTIMATE_COLOR = palette.ESTIMATE
PLANNED_COLOR = palette.PLANNED
OBSTACLE_COLOR = palette.OBSTACLE
BEACON_COLOR = palette.BEACON
DEAD_RECKONING_COLOR = palette.DEAD_RECKONING
robot_color, shade, pair_color = palette.robot_color, palette.shade, palette.pair_color
#                 name: (colour, width, marker, what it is)
LEVELS = {"r": (palette.LEVELS["r"], 2.0, "cross", "safety"),
          "R": (palette.LEVELS["R"], 1.5, "diamond", "detection"),
          "R_hat": (palette.LEVELS["R_hat"], 1.5, "square", "proximity")}
LEVEL_SYMBOL = {"r": "r", "R": "R", "R_hat": "R\u0302"}
NEES_BAND = (0.0506, 7.378)             # chi-square, 2 dof: 2.5 % and 97.5 % points
COLORMAP = "viridis"


def sigma3_ellipsoids(cov_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half sizes (K, 3) and quaternions (K, 4) of flat ellipsoids drawing the 3-sigma ellipses
    of K position covariances (K, 2, 2): major axis along the larger eigenvector."""
    vals, vecs = np.linalg.eigh(cov_xy)
    k = len(cov_xy)
    half = np.column_stack([3 * np.sqrt(np.maximum(vals[:, 1], 0)), 3 * np.sqrt(np.maximum(vals[:, 0], 0)),
                            np.full(k, 1e-3)])
    ang = np.arctan2(vecs[:, 1, 1], vecs[:, 0, 1]) / 2
    return half, np.column_stack([np.zeros(k), np.zeros(k), np.sin(ang), np.cos(ang)])


def dashed(a: np.ndarray, b: np.ndarray, phase_m: float, pattern=DASH_M) -> tuple[list[np.ndarray], float]:
    """The dashes of the segment a-b (points (3,)) of a dashed line whose pattern (drawn, left
    out) [m] stands at phase_m where a is: the dashes as 2-point strips, and the phase at b. A
    path drawn segment by segment keeps its pattern across segments."""
    on, off = pattern
    period = on + off
    length = float(np.linalg.norm(b[:2] - a[:2]))
    out, s = [], 0.0
    while s < length:
        p = (phase_m + s) % period
        step = min((on - p) if p < on else (period - p), length - s)
        if p < on and step > 1e-9:
            out.append(np.array([a + (b - a) * (s / length), a + (b - a) * ((s + step) / length)]))
        s += max(step, 1e-9)
    return out, (phase_m + length) % period


def _topdown(x0: float, x1: float, y0: float, y1: float, aspect: float = 1.0) -> rrb.EyeControls3D:
    """An eye straight down on the centre of the box [x0, x1] x [y0, y1], high enough that all of
    it shows in a view at least `aspect` times as wide as tall (the viewer's vertical field of
    view is 55 degrees)."""
    span = max(y1 - y0, (x1 - x0) / aspect)
    height = 0.5 * span / math.tan(math.radians(55.0) / 2)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=[cx, cy - 1e-3, height],
                             look_target=[cx, cy, 0.0], eye_up=[0.0, 1.0, 0.0])


VIEWER_FLUSH_S = 10.0  # longest wait at the end of a run for a live viewer to take the rest
SPAWN_PORT = 9876      # Rerun's default: a viewer already open there is reused


def viewer_url(viewer: str) -> str:
    """The gRPC URL a live stream goes to: ``"spawn"`` starts (or reuses) a local viewer on
    Rerun's default port; a URL must be Rerun's (rerun://, rerun+http://, rerun+https://)."""
    if viewer == "spawn":
        rr.spawn(port=SPAWN_PORT, connect=False)
        return f"rerun+http://127.0.0.1:{SPAWN_PORT}/proxy"
    if not viewer.startswith(("rerun://", "rerun+http://", "rerun+https://")):
        raise ValueError(f"recorder: viewer must be 'spawn' or a Rerun gRPC URL such as "
                         f"rerun+http://127.0.0.1:9876/proxy, got {viewer!r}")
    return viewer


def live_sinks(path: Path, viewer: str) -> tuple:
    """The recording file and the live stream, fed the same data (and the same blueprint)."""
    return rr.FileSink(str(path)), rr.GrpcSink(viewer_url(viewer))


class Recorder:
    """Buffers tick states and writes them to `path` as a Rerun recording."""

    def __init__(self, path: Path, scn, geometry, recording_id: str, coverage=None, viewer: str | None = None):
        """viewer: also stream live to a Rerun viewer or server, a gRPC URL
        (``rerun+http://HOST:PORT/proxy``) or ``"spawn"`` (start a local viewer); see ``live_sinks``."""
        self.scn = scn
        self.ids = [r.id for r in scn.robots]
        self._index = {rid: i for i, rid in enumerate(self.ids)}
        self.rec = rr.RecordingStream(f"testbed_{scn.name}", recording_id=recording_id)
        self.viewer = viewer
        if viewer is None:
            self.rec.save(str(path))
        else:
            self.rec.set_sinks(*live_sinks(path, viewer))
        self._writing = hold_while_writing(path)
        self.every = max(1, round(scn.physics.control_hz / scn.outputs.record_hz))
        self.flush_ticks = max(1, round(scn.outputs.flush_every_s * scn.physics.control_hz))
        self.seg_rows = max(1, round(TRAIL_SEGMENT_S * scn.physics.control_hz / self.every))
        self.coverage = coverage  # a CoverageMonitor, or None
        self._cov: list = []
        self._buf: list = []
        self._tel: dict[int, list] = {}
        self._path: list[list[np.ndarray]] = [[] for _ in self.ids]
        self._trail_last: list[np.ndarray | None] = [None for _ in self.ids]
        self._pending = 0
        self._maps_styled: set[str] = set()
        self._maps: dict[str, list] = {}
        self._track_last: np.ndarray | None = None
        self._ref_step = max(scn.duration_s / REF_MARKS, 1e-3)
        self._ref_next = 0.0
        self._refs: dict[str, float] = {}   # reference line entity -> value
        self.ellipse_max_m = ELLIPSE_MAX_ARENA_FRACTION * min(scn.arena.size_m)
        self._dash_phase = 0.0              # where the dead reckoning's dash pattern stands [m]
        self._noted: dict[str, bool] = {}   # robot (or "tracking", "slam") -> its last row was a note, not an ellipse
        self._static(geometry)
        self.rec.send_blueprint(self.blueprint())

    @staticmethod
    def _label_xyz(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Where robots at (x, y) have their names: below them, above everything else."""
        return np.column_stack([x, y - ROBOT_LABEL_OFFSET_M, np.full(len(x), 0.3)])

    def _shown(self, half: np.ndarray) -> np.ndarray:
        """Which 3-sigma ellipses (half sizes (K, 3)) are drawn: those within the arena's scale."""
        return half[:, 0] <= self.ellipse_max_m

    @staticmethod
    def _note(half: np.ndarray, who: str = "") -> list[str]:
        """The text that stands for ellipses not drawn (half sizes (K, 3)): short, since three
        robots starting a metre apart all have one until the mocap's first fixes."""
        return [f"{who} (3\u03c3 {a:.1f} m)" if who else f"3\u03c3 {a:.1f} m, not drawn" for a in half[:, 0]]

    # ------------------------------------------------------------------ layout
    def _has_agents(self) -> bool:
        return any(r.drive in ("agent", "external") for r in self.scn.robots)

    def _notes_ellipses(self) -> bool:
        """The arena view shows the robots' own 3-sigma rings (tracking and SLAM leave them out)."""
        return self._has_agents() and not (self.scn.tracking.enabled or self.scn.slam.enabled)

    def _plot(self, origin: str, name: str, contents=None, y_range=None, legend="RightTop") -> rrb.TimeSeriesView:
        """A time series over the whole run (0 to duration_s, and a margin), legend in a corner
        away from the start."""
        end_s = float(self.scn.duration_s) * (1 + TIME_AXIS_MARGIN)
        axis_x = rrb.TimeAxis(view_range=rr.TimeRange(start=rrb.TimeRangeBoundary.absolute(seconds=0.0),
                                                      end=rrb.TimeRangeBoundary.absolute(seconds=end_s)),
                              link="Independent")
        kw = {} if contents is None else {"contents": contents}
        return rrb.TimeSeriesView(origin=origin, name=name, axis_x=axis_x,
                                  axis_y=None if y_range is None else rrb.ScalarAxis(range=y_range, zoom_lock=False),
                                  plot_legend=rrb.PlotLegend(corner=legend, visible=legend is not None), **kw)

    def _arena_view(self, name: str, aspect: float = 1.0, exclude=()) -> rrb.Spatial3DView:
        """Top-down on the arena; everything at the time cursor except the paths (with history)."""
        w, h = self.scn.arena.size_m
        trail = rrb.VisibleTimeRanges(timeline=TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                      end=rrb.TimeRangeBoundary.cursor_relative())
        trails = [f"/world/trajectories/{rid}" for rid in self.ids]
        if self.scn.tracking.enabled:
            trails.append("/world/tracking/estimate_trail")
        if self.scn.slam.enabled:
            trails += ["/world/slam/estimate_trail", "/world/slam/dead_reckoning_trail"]
        return rrb.Spatial3DView(
            origin="/world", name=name,
            contents=["+ $origin/**", *[f"- /world/trajectories/{rid}/path" for rid in self.ids],
                      *[f"- {e}" for e in exclude]],
            overrides={e: trail for e in trails},
            # Room above the arena for the note on the rings, where there is one.
            eye_controls=_topdown(-0.45, w + 0.75, -0.6, h + 0.45 + (NOTE_ROOM_M if self._notes_ellipses() else 0.0),
                                  aspect),
            line_grid=rrb.LineGrid3D(visible=True, spacing=1.0, color=[70, 70, 70, 255], stroke_width=1.0),
        )

    def _map_view(self, entity: str, name: str, aspect: float = 1.0) -> rrb.Spatial3DView:
        """A heat map in arena coordinates, with the arena, obstacles, axes and the colour scale."""
        w, h = self.scn.arena.size_m
        return rrb.Spatial3DView(
            origin="/", name=name,
            contents=[f"+ /{entity}/**", "+ /coverage/scale/**", "+ /world/arena", "+ /world/axes",
                      "+ /world/obstacles"],
            eye_controls=_topdown(-0.45, w + 0.9, -0.6, h + 0.5, aspect), line_grid=False)

    def _robots_tab(self) -> rrb.Container:
        """The robots' signals: speed, yaw rate, wheels, torques, commands, estimation error."""
        rows = [rrb.Horizontal(self._plot("plots/speed", "Forward speed [m/s]"),
                               self._plot("plots/yaw_rate", "Yaw rate [rad/s]")),
                rrb.Horizontal(self._plot("plots/wheel_speed", "Wheel speed [rad/s] (dark: right)"),
                               self._plot("plots/torque", "Motor torque [N m] (dark: right)"))]
        if self._has_agents():
            rows.append(rrb.Horizontal(
                self._plot("plots/command", "Command v [m/s]", contents=[f"+ /plots/command/{rid}/v" for rid in self.ids]),
                self._plot("plots/command", "Command \u03c9 [rad/s]", contents=[f"+ /plots/command/{rid}/omega" for rid in self.ids])))
            rows.append(self._plot("plots/est_error", "Estimation error |estimate - truth| [m]"))
        return rrb.Vertical(*rows, name="Robots")

    def blueprint(self) -> rrb.Blueprint:
        w, h = self.scn.arena.size_m
        tabs = []
        if self.coverage is not None:
            # The thesis's five figures per experiment: trajectories, terminal heat map (left),
            # robot-robot distances, robot-obstacle distances, coverage error (right).
            diag = math.hypot(w, h)
            main = rrb.Horizontal(
                rrb.Vertical(self._arena_view("Trajectories (o start, x end)", aspect=1.3),
                             self._map_view("coverage/global", "Coverage (global map)", aspect=1.3)),
                rrb.Vertical(
                    self._plot("plots/robot_distances", "Robot-robot distance [m]",
                               y_range=[0.0, 1.6 * max(self.coverage.R_hat, 1e-3)]),
                    self._plot("plots/obstacle_distances", "Robot-obstacle distance [m]", y_range=[0.0, 1.2 * diag]),
                    rrb.Horizontal(
                        self._plot("plots/coverage_error", "Normalised coverage error", y_range=[0.0, 1.05],
                                   legend=None),
                        self._plot("plots/coverage_error_log10", "log10 coverage error", legend="LeftBottom")),
                ),
                column_shares=[2, 3], name="Coverage",
            )
            own = [self._map_view(f"coverage/robots/{r.id}", f"{r.id}'s own map", aspect=1.3)
                   for r in self.scn.robots if r.agent.kind == "coverage"]
            tabs.append(rrb.Grid(self._map_view("coverage/global", "Coverage (global map)", aspect=1.3), *own,
                                 grid_columns=2, name="Maps"))
        elif self.scn.tracking.enabled:
            # The robots' own pose ellipses are left out: the ellipse here is the target's.
            main = rrb.Horizontal(
                self._arena_view("Target (path), estimate (magenta, 3-sigma), sensors and their goals (rings)",
                                 exclude=[f"/world/estimates/{rid}/ellipse/**" for rid in self.ids]),
                # The NEES plot spans up to 8 (the band ends at 7.4) and is taller than the rest:
                # the viewer labels its unit ticks only where they stand far enough apart.
                rrb.Vertical(
                    self._plot("plots/tracking/error", "Tracking error [m]"),
                    self._plot("plots/tracking/trace_log10", "log10 tr(P_pp) [m^2]: estimate and plan"),
                    self._plot("plots/tracking/nees", "NEES (2 dof): expected 2, 95 % band", y_range=[0.0, 8.0]),
                    self._plot("plots/tracking/distance", "Sensor-target distance [m] and \u03c1"),
                    row_shares=[1.0, 1.0, 1.5, 1.0],
                ),
                column_shares=[3, 2], name="Tracking",
            )
        elif self.scn.slam.enabled:
            # The robots' own 3-sigma pose ellipses are left out: the ellipses here are the beacons'.
            main = rrb.Horizontal(
                self._arena_view("True path, SLAM estimate (magenta), dead reckoning (grey, dashed), beacons (3-sigma), plan",
                                 exclude=[f"/world/estimates/{rid}/ellipse/**" for rid in self.ids]),
                # The viewer labels a tick only where ticks stand far enough apart: the error
                # plot, whose dead reckoning spans most of a metre, gets the height for them.
                rrb.Vertical(
                    self._plot("plots/slam/trace_log10", "log10 tr(P)/M: estimate and plan"),
                    self._plot("plots/slam/error", "Robot position error [m]: SLAM and dead reckoning"),
                    self._plot("plots/slam/beacon_rms_error", "Beacon RMS error [m]"),
                    self._plot("plots/slam/nees_per_state", "NEES / M (expected 1)", y_range=[0.0, 4.0]),
                    self._plot("plots/slam/plan_time_ms", "Planning time per step [ms]"),
                    row_shares=[1.0, 2.0, 1.0, 1.0, 1.0],
                ),
                column_shares=[3, 2], name="SLAM",
            )
        else:
            main = rrb.Horizontal(
                self._arena_view("Arena"),
                rrb.Vertical(
                    self._plot("plots/speed", "Forward speed [m/s]"),
                    self._plot("plots/wheel_speed", "Wheel speed [rad/s] (dark: right)"),
                    self._plot("plots/torque", "Motor torque [N m] (dark: right)"),
                ),
                column_shares=[3, 2], name="Arena",
            )
        names = sorted({n for r in self.scn.robots if r.drive == "agent" for n in r.agent.controller_class.scalars})
        if names:  # the controllers' own scalars, one plot per name across robots
            tabs.append(rrb.Vertical(*[self._plot("plots/values", name, contents=[f"+ /plots/values/*/{name}"])
                                       for name in names], name="Values"))
        # The file is read as fast as it loads: "following" keeps the time cursor on the newest
        # data, so the viewer opens at the end of the run (and follows a run still being written).
        return rrb.Blueprint(
            rrb.Tabs(main, self._robots_tab(), *tabs, active_tab=0),
            rrb.TimePanel(timeline=TIMELINE, play_state="following", state="collapsed"),
            collapse_panels=True,
        )

    # ------------------------------------------------------------------ static parts
    def _static(self, g) -> None:
        rec = self.rec
        w, h = self.scn.arena.size_m
        rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world/arena", rr.LineStrips3D([[[0, 0, 0], [w, 0, 0], [w, h, 0], [0, h, 0], [0, 0, 0]]],
                                               colors=[[200, 200, 200]], radii=0.01), static=True)
        xs, ys = np.arange(0, math.floor(w) + 1), np.arange(0, math.floor(h) + 1)
        ticks = [[x, -0.18, 0] for x in xs] + [[-0.22, y, 0] for y in ys[1:]] + [[w + 0.4, -0.18, 0], [-0.22, h + 0.32, 0]]
        labels = [f"{x:g}" for x in xs] + [f"{y:g}" for y in ys[1:]] + ["x [m]", "y [m]"]
        rec.log("world/axes", rr.Points3D(ticks, labels=labels, radii=0.001, colors=[[150, 150, 150]],
                                          show_labels=True), static=True)
        obs = self.scn.obstacles
        if obs:  # low cylinders: seen from straight above, a tall one leans with the perspective
            rec.log("world/obstacles", rr.Cylinders3D(
                lengths=[0.2] * len(obs), radii=[o.radius_m for o in obs],
                centers=[[o.position_m[0], o.position_m[1], 0.1] for o in obs],
                colors=[OBSTACLE_COLOR] * len(obs), labels=[o.id for o in obs], fill_mode="solid"), static=True)
        length, width = g.footprint_m
        agents = {r.id for r in self.scn.robots if r.drive in ("agent", "external")}
        # The initial poses at t = 0, so that the robots stand where they start before the
        # first recorded tick (the timeline can start at 0 with other data).
        rec.set_time(TIMELINE, duration=0.0)
        for r in self.scn.robots:
            x, y, yaw = r.pose
            rec.log(f"world/robots/{r.id}", rr.Transform3D(translation=[x, y, 0.0],
                                                          quaternion=[0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]))
            # The name is logged on the timeline, not static: a static one would hide the notes
            # that stand in it for an ellipse not drawn.
            rec.log(f"world/labels/{r.id}", rr.Points3D(self._label_xyz(np.array([x]), np.array([y])), labels=[r.id]))
        for i, rid in enumerate(self.ids):
            c = robot_color(i)
            rec.log(f"world/robots/{rid}/body", rr.Boxes3D(half_sizes=[[length / 2, width / 2, 0.0625]],
                    centers=[[0, 0, 0.0625]], colors=[[*c, 200]], fill_mode="solid"), static=True)
            # A label's text takes its entity's colour: on the body it was blue on blue. Its own
            # entity, in a light shade, beside the body (and apart from the estimate drawn on it).
            rec.log(f"world/labels/{rid}", rr.Points3D.from_fields(colors=[shade(c, 1.6)], radii=[0.001], show_labels=True),
                    static=True)
            rec.log(f"world/robots/{rid}/heading", rr.Arrows3D(origins=[[0, 0, 0.13]], vectors=[[0.25, 0, 0]],
                    colors=[shade(c, 1.5)], radii=0.012), static=True)
            rec.log(f"world/trajectories/{rid}", rr.LineStrips3D.from_fields(colors=[c], radii=[0.008]), static=True)
            for series in ("speed", "yaw_rate"):
                rec.log(f"plots/{series}/{rid}", rr.SeriesLines(colors=[c], names=[rid]), static=True)
            for side, f in (("left", 1.0), ("right", 0.6)):
                for series in ("wheel_speed", "torque"):
                    rec.log(f"plots/{series}/{rid}/{side}", rr.SeriesLines(colors=[shade(c, f)], names=[f"{rid} {side}"]),
                            static=True)
            if rid in agents:
                rec.log(f"world/estimates/{rid}", rr.Points3D.from_fields(colors=[shade(c, 1.6)], radii=[0.02]), static=True)
                rec.log(f"world/estimates/{rid}/ellipse", rr.Ellipsoids3D.from_fields(
                    colors=[shade(c, 1.3)], fill_mode="majorwireframe", line_radii=[0.004]), static=True)
                rec.log(f"world/mocap/{rid}", rr.Points3D.from_fields(colors=[[255, 255, 255]], radii=[0.012]), static=True)
                for name in ("v", "omega"):
                    rec.log(f"plots/command/{rid}/{name}", rr.SeriesLines(colors=[c], names=[rid]), static=True)
                rec.log(f"plots/est_error/{rid}", rr.SeriesLines(colors=[c], names=[rid]), static=True)
        if self._notes_ellipses():
            # The rings are the filter's belief, not its error: the thesis's tuning (mocap noise
            # 1 m^2) keeps them at half a metre while the estimate is within centimetres.
            rec.log("world/notes/ellipses", rr.Points3D(
                [[w / 2, h + 0.4 + NOTE_ROOM_M, 0.0]], radii=0.001, colors=[[200, 200, 200]], show_labels=True,
                labels=[f"rings: 3\u03c3 of the thesis filter's own covariance (not its error)\n"
                        f"wider than {self.ellipse_max_m:g} m: not drawn, its size beside the robot's name"]), static=True)
        if self.coverage is not None:
            self._static_coverage()
        if self.scn.tracking.enabled:
            self._static_tracking()
        if self.scn.slam.enabled:
            self._static_slam()

    def _reference(self, entity: str, value: float, color, name: str, width: float = 1.5, marker: str = "circle") -> None:
        """A horizontal reference line: styled here, logged along the run by `_log_refs`."""
        self.rec.log(entity, rr.SeriesLines(colors=[color], names=[name], widths=[width]),
                     rr.SeriesPoints(colors=[color], names=[name], markers=[marker], marker_sizes=[3.0]), static=True)
        self._refs[entity] = float(value)

    def _static_coverage(self) -> None:
        rec, m = self.rec, self.coverage
        w, h = self.scn.arena.size_m
        for k, (i, j) in enumerate(m.pairs):
            a, b = m.ids[i], m.ids[j]
            rec.log(f"plots/robot_distances/{a}-{b}", rr.SeriesLines(colors=[pair_color(k)], names=[f"{a}-{b}"],
                                                                     widths=[1.5]), static=True)
        for k, name in enumerate(m.obstacle_names()):
            n_obst = max(1, len(m.obstacle_ids))
            rid, oid = m.ids[k // n_obst], m.obstacle_ids[k % n_obst]
            rec.log(f"plots/obstacle_distances/{name}", rr.SeriesLines(
                colors=[palette.obstacle_line_color(self._index[rid], k % n_obst)], names=[f"{rid}-{oid}"], widths=[1.5]),
                static=True)
        for plot, names in (("robot_distances", ("r", "R", "R_hat")), ("obstacle_distances", ("r", "R"))):
            for name in names:
                color, width, marker, what = LEVELS[name]
                value = {"r": m.r, "R": m.R, "R_hat": m.R_hat}[name]
                self._reference(f"plots/{plot}/level_{name}", value, color,
                                f"{LEVEL_SYMBOL[name]} = {value:g} m ({what})", width, marker)
        rec.log("plots/coverage_error", rr.SeriesLines(colors=[palette.COVERAGE_ERROR], names=["error"], widths=[2.0]),
                static=True)
        rec.log("plots/coverage_error_log10", rr.SeriesLines(colors=[palette.COVERAGE_ERROR], names=["log10 error"],
                                                             widths=[2.0]), static=True)
        sat = float(m.satisfactory)
        self._reference("plots/coverage_error_log10/satisfactory", math.log10(sat), palette.SATISFACTORY,
                        f"satisfactory = {sat:g}")
        # The colour scale: a bar right of the arena, 0 at the bottom, C* at the top.
        bar = np.repeat(np.arange(255, -1, -1, dtype=np.uint8)[:, None], 8, axis=1)  # first row on top
        rec.log("coverage/scale", rr.GridMap(data=bar.tobytes(), format=rr.components.ImageFormat(
            width=8, height=256, color_model="L", channel_datatype="U8"), cell_size=h / 256,
            translation=[w + 0.15, 0.0, 0.0], colormap=COLORMAP), static=True)
        c_star = float(self.scn.coverage.c_star)
        marks = [0.0, 0.25, 0.5, 0.75, 1.0]
        x_bar = w + 0.15 + 8 * h / 256
        rec.log("coverage/scale/labels", rr.Points3D(
            [[x_bar + 0.22, f * h, 0] for f in marks] + [[x_bar - 0.1, h + 0.3, 0]],
            labels=[f"{f * c_star:g}" for f in marks] + [f"C* = {c_star:g}"],
            radii=0.001, colors=[[200, 200, 200]], show_labels=True), static=True)

    def _static_tracking(self) -> None:
        rec = self.rec
        rec.log("world/tracking/estimate", rr.Points3D.from_fields(colors=[ESTIMATE_COLOR], radii=[0.03]), static=True)
        rec.log("world/tracking/estimate/ellipse", rr.Ellipsoids3D.from_fields(
            colors=[ESTIMATE_COLOR], fill_mode="majorwireframe", line_radii=[0.005]), static=True)
        rec.log("world/tracking/estimate/ellipse/note", rr.Points3D.from_fields(colors=[ESTIMATE_COLOR], radii=[0.001],
                                                                          show_labels=True), static=True)
        rec.log("world/tracking/estimate_trail", rr.LineStrips3D.from_fields(colors=[shade(ESTIMATE_COLOR, 0.7)],
                                                                            radii=[0.004]), static=True)
        rec.log("plots/tracking/error", rr.SeriesLines(colors=[ESTIMATE_COLOR], names=["error"], widths=[1.5]), static=True)
        rec.log("plots/tracking/trace", rr.SeriesLines(colors=[ESTIMATE_COLOR], names=["trace (estimate)"], widths=[1.5]),
                static=True)
        rec.log("plots/tracking/trace/planned", rr.SeriesLines(colors=[PLANNED_COLOR], names=["planned"], widths=[1.0]),
                rr.SeriesPoints(colors=[PLANNED_COLOR], names=["planned"], markers=["circle"], marker_sizes=[2.0]),
                static=True)
        rec.log("plots/tracking/trace_log10", rr.SeriesLines(colors=[ESTIMATE_COLOR], names=["log10 trace (estimate)"],
                                                             widths=[1.5]), static=True)
        rec.log("plots/tracking/trace_log10/planned", rr.SeriesLines(colors=[PLANNED_COLOR], names=["log10 planned"],
                                                                     widths=[1.0]),
                rr.SeriesPoints(colors=[PLANNED_COLOR], names=["log10 planned"], markers=["circle"], marker_sizes=[2.0]),
                static=True)
        rec.log("plots/tracking/nees", rr.SeriesLines(colors=[ESTIMATE_COLOR], names=["NEES"], widths=[1.5]), static=True)
        self._reference("plots/tracking/nees/expected", 2.0, palette.REFERENCE, "expected = 2", 2.0, "cross")
        self._reference("plots/tracking/nees/band_low", NEES_BAND[0], palette.BAND, f"95 % band {NEES_BAND[0]:g}", 1.0,
                        "square")
        self._reference("plots/tracking/nees/band_high", NEES_BAND[1], palette.BAND, f"95 % band {NEES_BAND[1]:g}", 1.0,
                        "square")
        sensors = [(i, r) for i, r in enumerate(self.scn.robots) if r.role == "sensor"]
        rhos = {r.tracking.rho_m for _, r in sensors}
        for i, r in sensors:
            c = robot_color(i)
            rec.log(f"world/tracking/goals/{r.id}", rr.LineStrips3D.from_fields(colors=[shade(c, 1.6)], radii=[0.008]),
                    static=True)
            rec.log(f"plots/tracking/distance/{r.id}", rr.SeriesLines(colors=[c], names=[r.id], widths=[1.5]), static=True)
            if len(rhos) > 1:
                self._reference(f"plots/tracking/distance/rho_{r.id}", r.tracking.rho_m, shade(c, 1.5),
                                f"\u03c1 {r.id} = {r.tracking.rho_m:g} m", 1.5, "cross")
        if len(rhos) == 1:
            rho = rhos.pop()
            self._reference("plots/tracking/distance/rho", rho, palette.REFERENCE, f"\u03c1 = {rho:g} m", 1.5, "cross")

    def _static_slam(self) -> None:
        rec, sl = self.rec, self.scn.slam
        b = np.array([x.position_m for x in sl.beacons], dtype=float).reshape(-1, 2)
        if len(b):
            rec.log("world/slam/beacons", rr.Cylinders3D(
                lengths=[0.4] * len(b), radii=[0.03] * len(b), centers=[[x, y, 0.2] for x, y in b],
                colors=[BEACON_COLOR] * len(b), labels=[x.id for x in sl.beacons], fill_mode="solid"), static=True)
        rec.log("world/slam/estimate/beacons", rr.Points3D.from_fields(colors=[ESTIMATE_COLOR], radii=[0.035]), static=True)
        rec.log("world/slam/estimate/beacons/ellipses", rr.Ellipsoids3D.from_fields(
            colors=[ESTIMATE_COLOR], fill_mode="majorwireframe", line_radii=[0.005]), static=True)
        rec.log("world/slam/estimate/beacons/ellipses/note", rr.Points3D.from_fields(colors=[ESTIMATE_COLOR], radii=[0.001],
                                                                               show_labels=True), static=True)
        rec.log("world/slam/estimate_trail", rr.LineStrips3D.from_fields(colors=[ESTIMATE_COLOR], radii=[0.006]), static=True)
        rec.log("world/slam/dead_reckoning_trail", rr.LineStrips3D.from_fields(colors=[DEAD_RECKONING_COLOR],
                                                                              radii=[0.005]), static=True)
        rec.log("world/slam/plan", rr.LineStrips3D.from_fields(colors=[PLANNED_COLOR], radii=[0.01]), static=True)
        for name, color, label in (("trace_per_state", ESTIMATE_COLOR, "tr(P)/M"), ("trace_log10", ESTIMATE_COLOR, "log10 tr(P)/M"),
                                   ("error/slam", ESTIMATE_COLOR, "SLAM"), ("error/dead_reckoning", DEAD_RECKONING_COLOR, "dead reckoning"),
                                   ("beacon_rms_error", BEACON_COLOR, "beacons"), ("nees_per_state", ESTIMATE_COLOR, "NEES / M"),
                                   ("plan_time_ms", PLANNED_COLOR, "planning")):
            rec.log(f"plots/slam/{name}", rr.SeriesLines(colors=[color], names=[label], widths=[1.5]), static=True)
        for name in ("trace_per_state/planned", "trace_log10/planned"):
            rec.log(f"plots/slam/{name}", rr.SeriesLines(colors=[PLANNED_COLOR], names=["planned"], widths=[1.0]),
                    rr.SeriesPoints(colors=[PLANNED_COLOR], names=["planned"], markers=["circle"], marker_sizes=[2.0]),
                    static=True)
        self._reference("plots/slam/nees_per_state/expected", 1.0, palette.REFERENCE, "expected = 1", 2.0, "cross")

    def _log_refs(self, t_s: float, force: bool = False) -> None:
        """The reference lines at t_s, every _ref_step of sim time (and at the end)."""
        if not self._refs or not (force or t_s >= self._ref_next):
            return
        self._ref_next = t_s + self._ref_step
        self.rec.set_time(TIMELINE, duration=t_s)
        for ent, value in self._refs.items():
            self.rec.log(ent, rr.Scalars([value]))

    # ------------------------------------------------------------------ data
    def add(self, st) -> None:
        """Buffer one TickState (every `every`-th tick is logged)."""
        if st.tick % self.every == 0:
            self._buf.append((st.t_s, st.pose.copy(), st.velocity.copy(), st.wheel_speed_radps.copy(), st.torque_nm.copy()))
        self._pending += 1
        if self._pending >= self.flush_ticks:
            self.flush()

    def add_telemetry(self, index: int, t_s: float, est: np.ndarray, cov: np.ndarray, mocap: np.ndarray,
                      command: tuple[float, float], error_m: float) -> None:
        """Buffer one agent TELEMETRY (estimate (3,), covariance (3, 3), accepted mocap pose (3,))."""
        self._tel.setdefault(index, []).append((t_s, est, cov, mocap, command, error_m))

    def _flush_telemetry(self) -> None:
        rec = self.rec
        for i, rows in self._tel.items():
            if not rows:
                continue
            rid = self.ids[i]
            t = np.array([r[0] for r in rows])
            est = np.array([r[1] for r in rows])
            cov = np.array([r[2] for r in rows])
            mz = np.array([r[3] for r in rows])
            cmd = np.array([r[4] for r in rows])
            err = np.array([r[5] for r in rows])
            rows.clear()
            idx = [rr.TimeColumn(TIMELINE, duration=t)]
            # Above the robot's body (0.125 m high) so that a top-down view shows them.
            xyz = np.column_stack([est[:, 0], est[:, 1], np.full(len(t), 0.15)])
            half, quat = sigma3_ellipsoids(cov[:, :2, :2])
            rr.send_columns(f"world/estimates/{rid}", indexes=idx, recording=rec,
                            columns=rr.Points3D.columns(positions=xyz))
            # A row whose ellipse is beyond the arena's scale is empty (it hides what an earlier
            # row drew), and the robot's name says the ellipse's size until one is drawn again.
            shown = self._shown(half)
            rr.send_columns(f"world/estimates/{rid}/ellipse", indexes=idx, recording=rec,
                            columns=rr.Ellipsoids3D.columns(centers=xyz[shown], half_sizes=half[shown],
                                                            quaternions=quat[shown]).partition(shown.astype(int)))
            if self._notes_ellipses() and (not shown.all() or self._noted.get(rid)):
                names = np.where(shown, rid, self._note(half, rid))
                rr.send_columns(f"world/labels/{rid}", indexes=idx, recording=rec,
                                columns=rr.Points3D.columns(labels=names))
                self._noted[rid] = not shown[-1]
            ok = np.all(np.isfinite(mz), axis=1)
            if ok.any():
                rr.send_columns(f"world/mocap/{rid}", indexes=[rr.TimeColumn(TIMELINE, duration=t[ok])], recording=rec,
                                columns=rr.Points3D.columns(positions=np.column_stack([mz[ok, 0], mz[ok, 1], np.full(ok.sum(), 0.16)])))
            for name, values in (("command/{}/v", cmd[:, 0]), ("command/{}/omega", cmd[:, 1]), ("est_error/{}", err)):
                rr.send_columns(f"plots/{name.format(rid)}", indexes=idx, recording=rec,
                                columns=rr.Scalars.columns(scalars=values))

    def add_track(self, t_s: float, est_xy: np.ndarray, P_pp: np.ndarray, error_m: float, nees: float,
                  planned_trace_m2: float, sensor_distances: dict[str, float]) -> None:
        """One fusion-centre estimate (a few per second: logged directly) and the true
        sensor-target distances at its time."""
        rec = self.rec
        rec.set_time(TIMELINE, duration=t_s)
        xyz = np.array([est_xy[0], est_xy[1], 0.15])
        half, quat = sigma3_ellipsoids(np.asarray(P_pp)[None])
        rec.log("world/tracking/estimate", rr.Points3D([xyz]))
        shown = self._shown(half)
        rec.log("world/tracking/estimate/ellipse", rr.Ellipsoids3D(centers=xyz[None][shown], half_sizes=half[shown],
                                                                   quaternions=quat[shown]))
        if not shown.all() or self._noted.get("tracking"):
            rec.log("world/tracking/estimate/ellipse/note", rr.Points3D(xyz[None][~shown] + [0, 0, 0.15],
                                                                        labels=self._note(half[~shown])))
            self._noted["tracking"] = not shown.all()
        if self._track_last is not None:
            rec.log("world/tracking/estimate_trail", rr.LineStrips3D([[self._track_last, xyz]]))
        self._track_last = xyz
        trace = float(np.trace(P_pp))
        for name, v in (("error", error_m), ("trace", trace), ("trace/planned", planned_trace_m2), ("nees", nees),
                        ("trace_log10", math.log10(max(trace, 1e-12))),
                        ("trace_log10/planned", math.log10(max(planned_trace_m2, 1e-12)))):
            rec.log(f"plots/tracking/{name}", rr.Scalars(v))
        for rid, d in sensor_distances.items():
            rec.log(f"plots/tracking/distance/{rid}", rr.Scalars(d))
        self._log_refs(t_s)

    def add_slam(self, t_s: float, mean: np.ndarray, P: np.ndarray, beacon_ids, dead_reckoning: np.ndarray,
                 plan: np.ndarray, row: dict) -> None:
        """One SLAM_ESTIMATE (once per step: logged directly): mean (3 + 2m,), joint covariance P,
        the dead-reckoning pose (3,), the planned path (K + 1, 3) and its scored figures."""
        rec = self.rec
        rec.set_time(TIMELINE, duration=t_s)
        m = len(beacon_ids)
        if m:
            xy = mean[3:].reshape(-1, 2)
            covs = np.array([P[3 + 2 * k:5 + 2 * k, 3 + 2 * k:5 + 2 * k] for k in range(m)])
            xyz = np.column_stack([xy, np.full(m, 0.02)])
            half, quat = sigma3_ellipsoids(covs)
            shown = self._shown(half)
            rec.log("world/slam/estimate/beacons", rr.Points3D(xyz))
            rec.log("world/slam/estimate/beacons/ellipses", rr.Ellipsoids3D(centers=xyz[shown], half_sizes=half[shown],
                                                                            quaternions=quat[shown]))
            if not shown.all() or self._noted.get("slam"):
                rec.log("world/slam/estimate/beacons/ellipses/note", rr.Points3D(xyz[~shown] + [0, 0, 0.15],
                                                                                 labels=self._note(half[~shown])))
                self._noted["slam"] = not shown.all()
        est = np.array([mean[0], mean[1], 0.15])
        dr = np.array([dead_reckoning[0], dead_reckoning[1], 0.14])
        last = getattr(self, "_slam_last_est", None)
        if last is not None:
            rec.log("world/slam/estimate_trail", rr.LineStrips3D([[last, est]]))
        self._slam_last_est = est
        last = getattr(self, "_slam_last_dr", None)
        if last is not None:
            dashes, self._dash_phase = dashed(last, dr, self._dash_phase)
            # An empty row where a step falls in a gap: the trail's history keeps the earlier ones.
            rec.log("world/slam/dead_reckoning_trail", rr.LineStrips3D(dashes))
        self._slam_last_dr = dr
        if len(plan) > 1:
            rec.log("world/slam/plan", rr.LineStrips3D([np.column_stack([plan[:, 0], plan[:, 1], np.full(len(plan), 0.16)])]))
        else:
            rec.log("world/slam/plan", rr.Clear(recursive=False))
        tr = row["trace_per_state"]
        values = [("trace_per_state", tr), ("trace_log10", math.log10(max(tr, 1e-12))), ("error/slam", row["robot_error_m"]),
                  ("error/dead_reckoning", row["dead_reckoning_error_m"]), ("nees_per_state", row["nees"] / row["dof"])]
        if row["beacon_rms_error_m"] is not None:
            values.append(("beacon_rms_error", row["beacon_rms_error_m"]))
        if row["objective"] is not None:
            values += [("trace_per_state/planned", row["objective"]),
                       ("trace_log10/planned", math.log10(max(row["objective"], 1e-12)))]
        if row["planned_steps"]:
            values.append(("plan_time_ms", 1e3 * row["plan_time_s"]))
        for name, v in values:
            rec.log(f"plots/slam/{name}", rr.Scalars(v))
        self._log_refs(t_s)

    def add_values(self, index: int, t_s: float, items) -> None:
        """What robot ``index``'s controller recorded at t_s (plug-in ``Outputs`` items): scalars
        as plots under ``plots/values/<id>/<name>``, shapes in the arena under
        ``world/values/<id>/<name>`` (a grid as a heat map scaled to its own range)."""
        rec, rid = self.rec, self.ids[index]
        rec.set_time(TIMELINE, duration=t_s)
        color = robot_color(index)
        for it in items:
            if it.kind == "scalar":
                rec.log(f"plots/values/{rid}/{it.name}", rr.Scalars(it.value))
                continue
            entity = f"world/values/{rid}/{it.name}"
            if it.kind == "points":
                xyz = np.column_stack([it.value, np.full(len(it.value), 0.02)])
                rec.log(entity, rr.Points3D(xyz, colors=[color], radii=0.03))
            elif it.kind == "line_strip":
                xyz = np.column_stack([it.value, np.full(len(it.value), 0.02)])
                rec.log(entity, rr.LineStrips3D([xyz], colors=[color], radii=0.012))
            else:
                g = np.asarray(it.value, dtype=float)
                lo, hi = float(g.min()), float(g.max())
                u8 = np.zeros(g.shape, dtype=np.uint8) if hi <= lo else ((g - lo) / (hi - lo) * 255).astype(np.uint8)
                x0, x1, y0, y1 = it.extent
                rec.log(entity, rr.GridMap.from_fields(
                    data=u8[::-1].tobytes(),  # a GridMap's first row is its top edge
                    format=rr.components.ImageFormat(width=g.shape[1], height=g.shape[0], color_model="L",
                                                     channel_datatype="U8"),
                    cell_size=(x1 - x0) / g.shape[1], translation=[x0, y0, -0.001], colormap=COLORMAP))

    def add_goal(self, t_s: float, rid: str, index: int, goal_xy: tuple[float, float]) -> None:
        """A sensor's next goal: a ring above the bodies (a goal is a few centimetres ahead of its
        sensor, so a point on the floor hid under it)."""
        self.rec.set_time(TIMELINE, duration=t_s)
        ring = np.column_stack([goal_xy[0] + GOAL_RING_M * np.cos(_RING), goal_xy[1] + GOAL_RING_M * np.sin(_RING),
                                np.full(len(_RING), 0.2)])
        self.rec.log(f"world/tracking/goals/{rid}", rr.LineStrips3D([ring]))

    def add_coverage(self, t_s: float, error: float, d_pairs: np.ndarray, d_obst: np.ndarray) -> None:
        self._cov.append((t_s, error, d_pairs.copy(), d_obst.ravel().copy()))

    def _map_geometry(self, shape: tuple[int, int]) -> tuple[float, tuple[float, float]]:
        """(cell size, lower-left corner) of a heat map whose cells are the coverage grid's nodes."""
        g = getattr(self.coverage, "grid", None)
        if g is not None and (g.n_rows, g.n_cols) == tuple(shape):
            s = float(g.spacing_m)
            return s, (g.origin_m[0] - s / 2, g.origin_m[1] - s / 2)
        w, _ = self.scn.arena.size_m
        s = w / shape[1]
        return s, (0.0, 0.0)

    def log_heatmap(self, t_s: float, heat_u8: np.ndarray, entity: str = "coverage/global") -> None:
        """Buffer an 8-bit map (0 = empty, 255 = C*; row 0 at y = 0) at t_s, placed on the arena."""
        heat = np.ascontiguousarray(heat_u8, dtype=np.uint8)
        if entity not in self._maps_styled:
            self._maps_styled.add(entity)
            s, (x0, y0) = self._map_geometry(heat.shape)
            self.rec.log(entity, rr.GridMap.from_fields(
                format=rr.components.ImageFormat(width=heat.shape[1], height=heat.shape[0], color_model="L",
                                                 channel_datatype="U8"),
                cell_size=s, translation=[x0, y0, -0.002], colormap=COLORMAP), static=True)
            rid = entity.rsplit("/", 1)[-1]
            if entity.startswith("coverage/robots/") and rid in self._index:
                w, h = self.scn.arena.size_m
                self.rec.log(f"{entity}/frame", rr.LineStrips3D(
                    [[[-0.05, -0.05, 0], [w + 0.05, -0.05, 0], [w + 0.05, h + 0.05, 0], [-0.05, h + 0.05, 0], [-0.05, -0.05, 0]]],
                    colors=[robot_color(self._index[rid])], radii=0.025), static=True)
        # A GridMap's first row is its top edge (as in an image): flip so that y is up. Sent at
        # the next flush, a few maps per chunk: the file's compression then works across maps
        # (about 7 kB a map at 160 x 160, against 20 kB one by one and 12 kB as PNG).
        self._maps.setdefault(entity, []).append((t_s, heat[::-1].tobytes()))

    def _flush_maps(self) -> None:
        for entity, maps in self._maps.items():
            if maps:
                rr.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=[m[0] for m in maps])],
                                columns=rr.GridMap.columns(data=[m[1] for m in maps]), recording=self.rec)
                maps.clear()

    def _flush_coverage(self) -> None:
        if not self._cov:
            return
        cov, self._cov = self._cov, []
        t = np.array([c[0] for c in cov])
        e = np.array([c[1] for c in cov])
        idx = [rr.TimeColumn(TIMELINE, duration=t)]
        rr.send_columns("plots/coverage_error", indexes=idx, recording=self.rec, columns=rr.Scalars.columns(scalars=e))
        rr.send_columns("plots/coverage_error_log10", indexes=idx, recording=self.rec,
                        columns=rr.Scalars.columns(scalars=np.log10(np.maximum(e, 1e-12))))
        for k, name in enumerate(self.coverage.pair_names()):
            rr.send_columns(f"plots/robot_distances/{name}", indexes=idx, recording=self.rec,
                            columns=rr.Scalars.columns(scalars=np.array([c[2][k] for c in cov])))
        for k, name in enumerate(self.coverage.obstacle_names()):
            rr.send_columns(f"plots/obstacle_distances/{name}", indexes=idx, recording=self.rec,
                            columns=rr.Scalars.columns(scalars=np.array([c[3][k] for c in cov])))

    def flush(self) -> None:
        """Send everything buffered as one column batch per entity, and have it written."""
        self._pending = 0
        self._flush_telemetry()
        self._flush_maps()
        if self.coverage is not None:
            self._flush_coverage()
        self._flush_ticks()
        # The SDK batches and writes on threads of its own: until they are done, a kill would
        # lose this batch too. A live viewer must not pace the run, so with one the write is
        # started, not awaited.
        self.rec.flush(timeout_sec=0.0) if self.viewer else self.rec.flush()

    def _flush_ticks(self) -> None:
        if not self._buf:
            return
        rec = self.rec
        t = np.array([b[0] for b in self._buf])
        pose = np.stack([b[1] for b in self._buf])      # (T, N, 3)
        vel = np.stack([b[2] for b in self._buf])
        wheel = np.stack([b[3] for b in self._buf])      # (T, N, 2)
        torque = np.stack([b[4] for b in self._buf])
        self._buf.clear()
        if self.coverage is not None:
            self._log_refs(float(t[0]))
            self._log_refs(float(t[-1]))
        idx = [rr.TimeColumn(TIMELINE, duration=t)]
        half = pose[:, :, 2] / 2
        starts = range(0, len(t), self.seg_rows)
        seg_t = np.array([t[min(k + self.seg_rows, len(t)) - 1] for k in starts])
        for i, rid in enumerate(self.ids):
            xyz = np.column_stack([pose[:, i, 0], pose[:, i, 1], np.zeros(len(t))])
            quat = np.column_stack([np.zeros(len(t)), np.zeros(len(t)), np.sin(half[:, i]), np.cos(half[:, i])])
            rr.send_columns(f"world/robots/{rid}", indexes=idx,
                            columns=rr.Transform3D.columns(translation=xyz, quaternion=quat), recording=rec)
            rr.send_columns(f"world/labels/{rid}", indexes=idx, recording=rec,
                            columns=rr.Points3D.columns(positions=self._label_xyz(pose[:, i, 0], pose[:, i, 1])))
            # The path as segments, each joined to the end of the previous one.
            pts = xyz + [0, 0, 0.005]
            strips = []
            for k in starts:
                seg = pts[k:k + self.seg_rows]
                prev = self._trail_last[i]
                strips.append(seg if prev is None else np.vstack([prev, seg]))
                self._trail_last[i] = seg[-1]
            rr.send_columns(f"world/trajectories/{rid}", indexes=[rr.TimeColumn(TIMELINE, duration=seg_t)],
                            columns=rr.LineStrips3D.columns(strips=strips), recording=rec)
            self._path[i].append(xyz)
            fwd = vel[:, i, 0] * np.cos(pose[:, i, 2]) + vel[:, i, 1] * np.sin(pose[:, i, 2])
            for name, values in (("speed", fwd), ("yaw_rate", vel[:, i, 2]),
                                 ("wheel_speed/{}/left", wheel[:, i, 0]), ("wheel_speed/{}/right", wheel[:, i, 1]),
                                 ("torque/{}/left", torque[:, i, 0]), ("torque/{}/right", torque[:, i, 1])):
                path = f"plots/{name.format(rid)}" if "{}" in name else f"plots/{name}/{rid}"
                rr.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=values), recording=rec)

    def close(self, t_end_s: float) -> None:
        """Flush, log each robot's whole path, and close the file so it is complete on disk."""
        if self.coverage is not None:
            self.log_heatmap(t_end_s, self.coverage.heat_u8())
        self.flush()
        self._log_refs(t_end_s, force=True)
        self.rec.set_time(TIMELINE, duration=t_end_s)
        have = [i for i, p in enumerate(self._path) if p]
        if have:
            starts = [self._path[i][0][0] + [0, 0, 0.01] for i in have]
            ends = [self._path[i][-1][-1] + [0, 0, 0.01] for i in have]
            self.rec.log("world/markers/start", rr.Points3D(starts, radii=0.05, colors=[robot_color(i) for i in have]),
                         static=True)
            # A cross per robot at its end point (no label: the robot's own label is right there),
            # wider than the robot and above it, since the robot ends on it; light on a dark
            # outline, so that it stands out on the body and on the paths.
            d = END_CROSS_M
            crosses = [s for e in ends for s in ([e + [-d, -d, 0.19], e + [d, d, 0.19]], [e + [-d, d, 0.19], e + [d, -d, 0.19]])]
            self.rec.log("world/markers/end", rr.LineStrips3D(
                [np.array(c) - [0, 0, 0.01] for c in crosses] + crosses, radii=[0.02] * len(crosses) + [0.011] * len(crosses),
                colors=[[20, 20, 20]] * len(crosses) + [shade(robot_color(i), 1.4) for i in have for _ in (0, 1)]))
        for i, rid in enumerate(self.ids):
            if self._path[i]:
                path = np.concatenate(self._path[i])
                step = max(1, len(path) // PATH_MAX_POINTS)
                self.rec.log(f"world/trajectories/{rid}/path",
                             rr.LineStrips3D([path[::step] + [0, 0, 0.005]], colors=[robot_color(i)], radii=0.008))
        # A live viewer that went away must not hold the run's end: its share is bounded.
        self.rec.flush(timeout_sec=VIEWER_FLUSH_S) if self.viewer else self.rec.flush()
        self.rec.disconnect()
        if self._writing is not None:
            self._writing.close()
