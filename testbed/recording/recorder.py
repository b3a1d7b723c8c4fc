"""Write a run to a Rerun .rrd file, headless, in batches.

Each Rerun call costs far more than appending to a numpy buffer, so ticks are buffered and
sent as columns (`send_columns`) once per `outputs.flush_every_s` of sim time. The file sink
writes as it goes: an interrupted run keeps everything up to its last flush.

Entity layout (timeline `sim_time`, seconds):
  world/arena                      arena outline (static)
  world/obstacles                  cylinders (static)
  world/robots/<id>                Transform3D: true pose; children body (footprint box) and heading
  world/trajectories/<id>          Points3D per logged tick (the blueprint shows all past points)
  world/trajectories/<id>/path     LineStrips3D of the whole path, logged at the end
  plots/speed/<id>                 forward speed [m/s]
  plots/yaw_rate/<id>              yaw rate [rad/s]
  plots/wheel_speed/<id>/{left,right}   side wheel speed [rad/s]
  plots/torque/<id>/{left,right}        side motor torque [N m]
With agents (the full stack), from their TELEMETRY:
  world/estimates/<id>             Kalman estimate (point) and its 3-sigma covariance ellipse
  world/mocap/<id>                 the pose the mocap reported and the agent accepted
  plots/command/<id>/{v,omega}     the command the agent sent [m/s, rad/s]
  plots/est_error/<id>             |estimate - truth| [m]
With coverage enabled:
  coverage/global                  global coverage heat map from the true poses (8-bit grey PNG,
                                   0 = empty, 255 = C*; y up), every coverage.record_every_s
  coverage/robots/<id>             each coverage robot's own map, as its agent knows it (merges
                                   included), from its COVERAGE_MAP datagrams
  plots/coverage_error             normalised coverage error
  plots/robot_distances/<a>-<b>    robot-robot distance, with plots/robot_distances/level_{r,R,R_hat}
  plots/obstacle_distances/<a>-<o> robot-obstacle distance, with level_{r,R}
  world/markers                    trajectory start (circle) and end (cross) markers
With tracking enabled, from the fusion centre's TRACK and GOAL datagrams (once per period):
  world/tracking/estimate          target estimate, with /ellipse its 3-sigma position ellipse
  world/tracking/goals/<id>        each sensor's planned next sensing location
  plots/tracking/error             |estimate - true target position| [m]
  plots/tracking/trace             tr(P_pp) of the estimate [m^2], with /planned the plan's prediction
  plots/tracking/nees              e^T P_pp^-1 e (2 degrees of freedom)
  plots/tracking/distance/<id>     true sensor-target distance [m] (rho is the planner's minimum)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

TIMELINE = "sim_time"
PATH_MAX_POINTS = 5000
_PALETTE = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189],
                     [140, 86, 75], [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207]], dtype=np.uint8)


def sigma3_ellipsoids(cov_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half sizes (K, 3) and quaternions (K, 4) of flat ellipsoids drawing the 3-sigma ellipses
    of K position covariances (K, 2, 2): major axis along the larger eigenvector."""
    vals, vecs = np.linalg.eigh(cov_xy)
    k = len(cov_xy)
    half = np.column_stack([3 * np.sqrt(np.maximum(vals[:, 1], 0)), 3 * np.sqrt(np.maximum(vals[:, 0], 0)),
                            np.full(k, 1e-3)])
    ang = np.arctan2(vecs[:, 1, 1], vecs[:, 0, 1]) / 2
    return half, np.column_stack([np.zeros(k), np.zeros(k), np.sin(ang), np.cos(ang)])


def robot_color(i: int) -> np.ndarray:
    return _PALETTE[i % len(_PALETTE)]


class Recorder:
    """Buffers tick states and writes them to `path` as a Rerun recording."""

    def __init__(self, path: Path, scn, geometry, recording_id: str, coverage=None):
        self.scn = scn
        self.ids = [r.id for r in scn.robots]
        self.rec = rr.RecordingStream(f"testbed_{scn.name}", recording_id=recording_id)
        self.rec.save(str(path))
        self.every = max(1, round(scn.physics.control_hz / scn.outputs.record_hz))
        self.flush_ticks = max(1, round(scn.outputs.flush_every_s * scn.physics.control_hz))
        self.coverage = coverage  # a CoverageMonitor, or None
        self._cov: list = []
        self._levels_logged = False
        self._starts = None
        self._buf: list = []
        self._tel: dict[int, list] = {}
        self._path: list[list[np.ndarray]] = [[] for _ in self.ids]
        self._pending = 0
        self._static(geometry)
        self.rec.send_blueprint(self.blueprint())

    def blueprint(self) -> rrb.Blueprint:
        trail = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.cursor_relative())
        if self.coverage is not None:
            # The thesis's five figures per experiment: trajectories, robot-robot distances,
            # robot-obstacle distances, coverage error, terminal heat map.
            return rrb.Blueprint(
                rrb.Horizontal(
                    rrb.Vertical(
                        rrb.Spatial3DView(origin="world", name="Trajectories", time_ranges=[trail]),
                        rrb.Horizontal(
                            rrb.Spatial2DView(origin="coverage/global", name="Coverage (global map)"),
                            *[rrb.Spatial2DView(origin=f"coverage/robots/{r.id}", name=f"{r.id}'s own map")
                              for r in self.scn.robots if r.agent.controller == "coverage"],
                        ),
                        row_shares=[3, 2],
                    ),
                    rrb.Vertical(
                        rrb.TimeSeriesView(origin="plots/robot_distances", name="Robot-robot distance [m]"),
                        rrb.TimeSeriesView(origin="plots/obstacle_distances", name="Robot-obstacle distance [m]"),
                        rrb.TimeSeriesView(origin="plots/coverage_error", name="Normalised coverage error"),
                    ),
                    column_shares=[3, 2],
                ),
                collapse_panels=True,
            )
        if self.scn.tracking.enabled:
            return rrb.Blueprint(
                rrb.Horizontal(
                    rrb.Spatial3DView(origin="world", name="Target, estimate (3-sigma), sensors and their goals",
                                      time_ranges=[trail]),
                    rrb.Vertical(
                        rrb.TimeSeriesView(origin="plots/tracking/error", name="Tracking error [m]"),
                        rrb.TimeSeriesView(origin="plots/tracking/trace", name="tr(P_pp) [m^2]"),
                        rrb.TimeSeriesView(origin="plots/tracking/nees", name="NEES (2 dof)"),
                        rrb.TimeSeriesView(origin="plots/tracking/distance", name="Sensor-target distance [m]"),
                    ),
                    column_shares=[3, 2],
                ),
                collapse_panels=True,
            )
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin="world", name="Arena", time_ranges=[trail]),
                rrb.Vertical(
                    rrb.TimeSeriesView(origin="plots/speed", name="Forward speed [m/s]"),
                    rrb.TimeSeriesView(origin="plots/wheel_speed", name="Wheel speed [rad/s]"),
                    rrb.TimeSeriesView(origin="plots/torque", name="Motor torque [N m]"),
                ),
                column_shares=[3, 2],
            ),
            collapse_panels=True,
        )

    def _static(self, g) -> None:
        rec = self.rec
        w, h = self.scn.arena.size_m
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world/arena", rr.LineStrips3D([[[0, 0, 0], [w, 0, 0], [w, h, 0], [0, h, 0], [0, 0, 0]]],
                                               colors=[[200, 200, 200]], radii=0.01), static=True)
        obs = self.scn.obstacles
        if obs:
            scale = [o.radius_m / 0.1 for o in obs]
            rec.log("world/obstacles", rr.Cylinders3D(
                lengths=[0.5 * s for s in scale], radii=[o.radius_m for o in obs],
                centers=[[o.position_m[0], o.position_m[1], 0.25 * s] for o, s in zip(obs, scale)],
                colors=[[140, 140, 140]] * len(obs), labels=[o.id for o in obs]), static=True)
        length, width = g.footprint_m
        for i, rid in enumerate(self.ids):
            c = robot_color(i)
            rec.log(f"world/robots/{rid}/body", rr.Boxes3D(half_sizes=[[length / 2, width / 2, 0.0625]],
                    centers=[[0, 0, 0.0625]], colors=[c], labels=[rid], fill_mode="solid"), static=True)
            rec.log(f"world/robots/{rid}/heading", rr.Arrows3D(origins=[[0, 0, 0.13]], vectors=[[0.25, 0, 0]],
                    colors=[c]), static=True)
            for series in ("speed", "yaw_rate"):
                rec.log(f"plots/{series}/{rid}", rr.SeriesLines(colors=[c], names=[rid]), static=True)
            for side, shade in (("left", 1.0), ("right", 0.6)):
                for series in ("wheel_speed", "torque"):
                    rec.log(f"plots/{series}/{rid}/{side}", rr.SeriesLines(colors=[(c * shade).astype(np.uint8)],
                            names=[f"{rid} {side}"]), static=True)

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
            ones = np.ones(len(t), dtype=int)
            xyz = np.column_stack([est[:, 0], est[:, 1], np.full(len(t), 0.01)])
            half, quat = sigma3_ellipsoids(cov[:, :2, :2])
            rr.send_columns(f"world/estimates/{rid}", indexes=idx, recording=rec,
                            columns=rr.Points3D.columns(positions=xyz).partition(ones))
            rr.send_columns(f"world/estimates/{rid}/ellipse", indexes=idx, recording=rec,
                            columns=rr.Ellipsoids3D.columns(centers=xyz, half_sizes=half, quaternions=quat).partition(ones))
            ok = np.all(np.isfinite(mz), axis=1)
            if ok.any():
                rr.send_columns(f"world/mocap/{rid}", indexes=[rr.TimeColumn(TIMELINE, duration=t[ok])], recording=rec,
                                columns=rr.Points3D.columns(positions=np.column_stack([mz[ok, 0], mz[ok, 1], np.full(ok.sum(), 0.02)])).partition(np.ones(ok.sum(), dtype=int)))
            for name, values in (("command/{}/v", cmd[:, 0]), ("command/{}/omega", cmd[:, 1]), ("est_error/{}", err)):
                rr.send_columns(f"plots/{name.format(rid)}", indexes=idx, recording=rec,
                                columns=rr.Scalars.columns(scalars=values))

    def add_track(self, t_s: float, est_xy: np.ndarray, P_pp: np.ndarray, error_m: float, nees: float,
                  planned_trace_m2: float, sensor_distances: dict[str, float]) -> None:
        """One fusion-centre estimate (a few per second: logged directly) and the true
        sensor-target distances at its time."""
        rec = self.rec
        rec.set_time(TIMELINE, duration=t_s)
        xyz = [est_xy[0], est_xy[1], 0.02]
        half, quat = sigma3_ellipsoids(np.asarray(P_pp)[None])
        rec.log("world/tracking/estimate", rr.Points3D([xyz], colors=[[255, 0, 255]], radii=0.03, labels=["estimate"]))
        rec.log("world/tracking/estimate/ellipse", rr.Ellipsoids3D(centers=[xyz], half_sizes=half, quaternions=quat,
                                                                   colors=[[255, 0, 255]]))
        for name, v in (("error", error_m), ("trace", float(np.trace(P_pp))), ("trace/planned", planned_trace_m2),
                        ("nees", nees)):
            rec.log(f"plots/tracking/{name}", rr.Scalars(v))
        for rid, d in sensor_distances.items():
            rec.log(f"plots/tracking/distance/{rid}", rr.Scalars(d))

    def add_goal(self, t_s: float, rid: str, index: int, goal_xy: tuple[float, float]) -> None:
        self.rec.set_time(TIMELINE, duration=t_s)
        self.rec.log(f"world/tracking/goals/{rid}", rr.Points3D([[goal_xy[0], goal_xy[1], 0.01]], colors=[robot_color(index)],
                                                                  radii=0.02))

    def add_coverage(self, t_s: float, error: float, d_pairs: np.ndarray, d_obst: np.ndarray) -> None:
        self._cov.append((t_s, error, d_pairs.copy(), d_obst.ravel().copy()))

    def log_heatmap(self, t_s: float, heat_u8: np.ndarray, entity: str = "coverage/global") -> None:
        import cv2
        # 8-bit grey PNG (0 = empty, 255 = C*): a few kB per map. Row 0 is y = 0: flip so y is up.
        ok, png = cv2.imencode(".png", np.ascontiguousarray(heat_u8[::-1]), [cv2.IMWRITE_PNG_COMPRESSION, 9])
        self.rec.set_time(TIMELINE, duration=t_s)
        self.rec.log(entity, rr.EncodedImage(contents=png.tobytes(), media_type="image/png"))

    def _flush_coverage(self) -> None:
        if not self._cov:
            return
        cov, self._cov = self._cov, []
        t = np.array([c[0] for c in cov])
        idx = [rr.TimeColumn(TIMELINE, duration=t)]
        rr.send_columns("plots/coverage_error", indexes=idx, recording=self.rec,
                        columns=rr.Scalars.columns(scalars=np.array([c[1] for c in cov])))
        for k, name in enumerate(self.coverage.pair_names()):
            rr.send_columns(f"plots/robot_distances/{name}", indexes=idx, recording=self.rec,
                            columns=rr.Scalars.columns(scalars=np.array([c[2][k] for c in cov])))
        for k, name in enumerate(self.coverage.obstacle_names()):
            rr.send_columns(f"plots/obstacle_distances/{name}", indexes=idx, recording=self.rec,
                            columns=rr.Scalars.columns(scalars=np.array([c[3][k] for c in cov])))

    def _log_levels(self, t_s: float) -> None:
        """The r, R and R-hat levels as flat lines (two points each: start and now)."""
        m = self.coverage
        for plot, levels in (("robot_distances", {"r": m.r, "R": m.R, "R_hat": m.R_hat}),
                             ("obstacle_distances", {"r": m.r, "R": m.R})):
            for name, value in levels.items():
                ent = f"plots/{plot}/level_{name}"
                if not self._levels_logged:
                    self.rec.log(ent, rr.SeriesLines(colors=[[128, 128, 128]], names=[f"{name} = {value:g} m"], widths=[1.0]), static=True)
                self.rec.set_time(TIMELINE, duration=t_s)
                self.rec.log(ent, rr.Scalars([value]))

    def flush(self) -> None:
        """Send everything buffered as one column batch per entity."""
        self._pending = 0
        self._flush_telemetry()
        if self.coverage is not None:
            self._flush_coverage()
            if not self._levels_logged and self._buf:
                self._log_levels(self._buf[0][0])
                self._levels_logged = True
        if not self._buf:
            return
        rec = self.rec
        t = np.array([b[0] for b in self._buf])
        pose = np.stack([b[1] for b in self._buf])      # (T, N, 3)
        vel = np.stack([b[2] for b in self._buf])
        wheel = np.stack([b[3] for b in self._buf])      # (T, N, 2)
        torque = np.stack([b[4] for b in self._buf])
        self._buf.clear()
        idx = [rr.TimeColumn(TIMELINE, duration=t)]
        half = pose[:, :, 2] / 2
        for i, rid in enumerate(self.ids):
            xyz = np.column_stack([pose[:, i, 0], pose[:, i, 1], np.zeros(len(t))])
            quat = np.column_stack([np.zeros(len(t)), np.zeros(len(t)), np.sin(half[:, i]), np.cos(half[:, i])])
            rr.send_columns(f"world/robots/{rid}", indexes=idx,
                            columns=rr.Transform3D.columns(translation=xyz, quaternion=quat), recording=rec)
            rr.send_columns(f"world/trajectories/{rid}", indexes=idx,
                            columns=rr.Points3D.columns(positions=xyz + [0, 0, 0.005]).partition(np.ones(len(t), dtype=int)),
                            recording=rec)
            self._path[i].append(xyz)
            fwd = vel[:, i, 0] * np.cos(pose[:, i, 2]) + vel[:, i, 1] * np.sin(pose[:, i, 2])
            for name, values in (("speed", fwd), ("yaw_rate", vel[:, i, 2]),
                                 ("wheel_speed/{}/left", wheel[:, i, 0]), ("wheel_speed/{}/right", wheel[:, i, 1]),
                                 ("torque/{}/left", torque[:, i, 0]), ("torque/{}/right", torque[:, i, 1])):
                path = f"plots/{name.format(rid)}" if "{}" in name else f"plots/{name}/{rid}"
                rr.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=values), recording=rec)

    def close(self, t_end_s: float) -> None:
        """Flush, log each robot's whole path, and close the file so it is complete on disk."""
        self.flush()
        if self.coverage is not None:
            self._log_levels(t_end_s)
            self.log_heatmap(t_end_s, self.coverage.heat_u8())
        self.rec.set_time(TIMELINE, duration=t_end_s)
        starts = [p[0][0] for p in self._path if p]
        ends = [p[-1][-1] for p in self._path if p]
        if starts:
            self.rec.log("world/markers/start", rr.Points3D(starts, radii=0.05, colors=[robot_color(i) for i in range(len(starts))]), static=True)
            self.rec.log("world/markers/end", rr.Points3D(ends, radii=0.05, colors=[robot_color(i) for i in range(len(ends))],
                                                           labels=[f"{rid} end" for rid in self.ids[:len(ends)]]))
        for i, rid in enumerate(self.ids):
            if self._path[i]:
                path = np.concatenate(self._path[i])
                step = max(1, len(path) // PATH_MAX_POINTS)
                self.rec.log(f"world/trajectories/{rid}/path",
                             rr.LineStrips3D([path[::step] + [0, 0, 0.005]], colors=[robot_color(i)], radii=0.008))
        self.rec.flush()
        self.rec.disconnect()
