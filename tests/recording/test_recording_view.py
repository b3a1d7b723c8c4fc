"""What a person sees in the viewer, checked without one: the recording and its blueprint read
back with the SDK. Synthetic runs (no simulator), a few hundred ticks each."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from rerun.chunk import RrdReader

from testbed.coverage.grid import Grid
from testbed.recording import recorder as R
from testbed.recording.readback import (blueprint, component_rows, entity_rows, heatmaps, scalar_series,
                                         static_components, transforms)
from testbed.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
GEOMETRY = SimpleNamespace(footprint_m=(0.2, 0.15))
DURATION = 12.0


class FakeMonitor:
    """What the recorder reads of a CoverageMonitor."""

    def __init__(self, scn):
        self.ids = [r.id for r in scn.robots]
        self.obstacle_ids = [o.id for o in scn.obstacles]
        self.pairs = [(i, j) for i in range(len(self.ids)) for j in range(i + 1, len(self.ids))]
        self.r, self.R, self.R_hat, self.satisfactory = 0.5, 1.0, 3.0, 0.001
        n = scn.coverage.cells
        self.grid = Grid(n_rows=n, n_cols=n, spacing_m=scn.arena.size_m[0] / n, origin_m=(0.0, 0.0))
        self.heat = np.zeros((n, n), dtype=np.uint8)

    def pair_names(self):
        return [f"{self.ids[i]}-{self.ids[j]}" for i, j in self.pairs]

    def obstacle_names(self):
        return [f"{rid}-{oid}" for rid in self.ids for oid in self.obstacle_ids]

    def heat_u8(self):
        return self.heat


def _ticks(scn, rec, on_record=None):
    """Feed DURATION s of robots driving circles; on_record(t, pose) at each recorded tick."""
    n, hz = len(scn.robots), scn.physics.control_hz
    for k in range(int(DURATION * hz) + 1):
        t = k / hz
        phase = 0.2 * t + np.arange(n)
        pose = np.column_stack([2.5 + np.cos(phase), 2.5 + np.sin(phase), phase + np.pi / 2])
        vel = np.column_stack([-0.2 * np.sin(phase), 0.2 * np.cos(phase), np.full(n, 0.2)])
        rec.add(SimpleNamespace(tick=k, t_s=t, pose=pose, velocity=vel, wheel_speed_radps=np.ones((n, 2)),
                                torque_nm=np.zeros((n, 2))))
        if on_record and k % rec.every == 0:
            on_record(t, pose)
    return t


@pytest.fixture(scope="module")
def coverage_run(tmp_path_factory):
    scn = load_scenario(ROOT / "scenarios/thesis/exp1.yaml", [f"duration_s={DURATION}"])
    mon = FakeMonitor(scn)
    path = tmp_path_factory.mktemp("cov") / "recording.rrd"
    rec = R.Recorder(path, scn, GEOMETRY, "test", coverage=mon)
    logged = []

    def on_record(t, pose):
        for i in range(len(scn.robots)):
            cov = np.diag([0.5 / (1 + t), 0.2 / (1 + t), 0.01])
            if i == 2:  # r3 out of the camera's view: its filter's sigma grows 0.1 m per second
                cov = np.diag([(0.1 * t) ** 2, (0.05 * t) ** 2, 0.01])
            rec.add_telemetry(i, t, pose[i], cov, pose[i], (0.1, 0.2), 0.01)
        d = np.array([np.hypot(*(pose[i, :2] - pose[j, :2])) for i, j in mon.pairs])
        rec.add_coverage(t, 1.0 / (1 + t), d, np.ones((len(scn.robots), len(scn.obstacles))))
        if round(t * 10) % 20 == 0:  # a map every 2 s
            mon.heat = np.zeros_like(mon.heat)
            mon.heat[: 1 + int(t), : 2 + int(t)] = np.uint8(min(255, 20 * t))
            rec.log_heatmap(t, mon.heat)
            logged.append((t, mon.heat.copy()))
            rec.log_heatmap(t, mon.heat, entity="coverage/robots/r2")

    t_end = _ticks(scn, rec, on_record)
    rec.close(t_end)
    return SimpleNamespace(scn=scn, path=path, bp=blueprint(path), maps=logged, mon=mon, t_end=t_end)


@pytest.fixture(scope="module")
def tracking_run(tmp_path_factory):
    scn = load_scenario(ROOT / "scenarios/tracking/two_sensors.yaml", [f"duration_s={DURATION}"])
    path = tmp_path_factory.mktemp("trk") / "recording.rrd"
    rec = R.Recorder(path, scn, GEOMETRY, "test")

    def on_record(t, pose):
        if round(t * 100) % 50 == 0 and t > 0:  # an estimate every 0.5 s
            rec.add_track(t, pose[0, :2] + 0.01, np.diag([0.02, 0.01]) / t, 0.01, 1.5, 0.02 / t,
                          {"s1": 1.1, "s2": 0.9})
            rec.add_goal(t, "s1", 1, (1.0, 2.0))

    t_end = _ticks(scn, rec, on_record)
    rec.close(t_end)
    return SimpleNamespace(scn=scn, path=path, bp=blueprint(path))


def _views(bp, cls=None):
    return {k: v for k, v in bp.items() if k.count("/") == 2 and k.startswith("/view/")
            and (cls is None or v.get("ViewBlueprint:class_identifier") == cls)}


def _view(bp, origin):
    return next(k for k, v in _views(bp).items() if v.get("ViewBlueprint:space_origin") == origin)


def _rgb(packed) -> tuple[int, int, int]:
    v = packed[0] if isinstance(packed, list) else packed
    return (v >> 24) & 255, (v >> 16) & 255, (v >> 8) & 255


_STATIC: dict = {}


def _static(path, entity):
    if path not in _STATIC:
        _STATIC[path] = static_components(path)
    return _STATIC[path].get(entity, {})


def _color(path, entity, component):
    return _rgb(_static(path, entity)[component])


def _tabs(bp):
    root = next(v for v in bp.values() if v.get("ContainerBlueprint:container_kind") == 1)  # Tabs
    return {bp["/" + c].get("ContainerBlueprint:display_name"): "/" + c for c in root["ContainerBlueprint:contents"]}


def _views_under(bp, container):
    out = []
    for child in bp[container].get("ContainerBlueprint:contents", []):
        out += _views_under(bp, "/" + child) if child.startswith("container/") else ["/" + child]
    return out


def test_arena_view_shows_the_time_cursor_and_only_the_paths_with_history(coverage_run):
    bp, path = coverage_run.bp, coverage_run.path
    view = _view(bp, "/world")
    assert not any(k.startswith(view + "/VisibleTimeRanges") for k in bp), "the view keeps the latest-at default"
    overrides = {k.split("/overrides/")[1].removesuffix("/visualizers") for k in bp
                 if k.startswith(view + "/ViewContents/overrides/") and "VisibleTimeRanges:ranges" in bp[k]}
    assert overrides == {f"world/trajectories/{rid}" for rid in ("r1", "r2", "r3")}
    # One ellipse per telemetry row: at the cursor exactly one shows.
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path == "/world/estimates/r1/ellipse":
            batch = chunk.to_record_batch()
            if "sim_time" in batch.schema.names:
                sizes = batch.column(batch.schema.names.index("Ellipsoids3D:half_sizes")).to_pylist()
                assert all(len(s) == 1 for s in sizes)
    assert entity_rows(path)["/world/estimates/r1/ellipse"] >= DURATION * coverage_run.scn.outputs.record_hz


def test_paths_are_budgeted_segments_that_join(coverage_run):
    path, scn = coverage_run.path, coverage_run.scn
    strips, times = [], []
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path == "/world/trajectories/r2":
            batch = chunk.to_record_batch()
            if "sim_time" in batch.schema.names:
                times += list(batch.column(batch.schema.names.index("sim_time")).to_numpy(zero_copy_only=False))
                strips += [np.array(s[0]) for s in batch.column(batch.schema.names.index("LineStrips3D:strips")).to_pylist()]
    # About one segment per TRAIL_SEGMENT_S (plus one per flush), not one row per tick.
    assert len(strips) <= DURATION / R.TRAIL_SEGMENT_S + DURATION / scn.outputs.flush_every_s + 2
    assert len(strips) >= DURATION / R.TRAIL_SEGMENT_S
    order = np.argsort(times)
    for a, b in zip(order[:-1], order[1:]):
        np.testing.assert_allclose(strips[a][-1], strips[b][0])
    assert "/world/trajectories/r2/path" in entity_rows(path)
    view = _view(coverage_run.bp, "/world")
    assert "- /world/trajectories/r2/path" in coverage_run.bp[view + "/ViewContents"]["ViewContents:query"]


def test_arena_view_looks_straight_down_on_the_arena(coverage_run, tracking_run):
    for run in (coverage_run, tracking_run):
        w, h = run.scn.arena.size_m
        eye = run.bp[_view(run.bp, "/world") + "/EyeControls3D"]
        pos, target = np.array(eye["EyeControls3D:position"]), np.array(eye["EyeControls3D:look_target"])
        assert 0 < target[0] < w and 0 < target[1] < h and target[2] == 0
        look = target - pos
        assert look[2] < 0 and np.hypot(*look[:2]) < 1e-2 * abs(look[2]), "straight down"
        assert max(w, h) < abs(look[2]) < 3 * max(w, h), "fitted to the arena"
        np.testing.assert_allclose(eye["EyeControls3D:eye_up"], [0, 1, 0])


def test_a_robots_tab_with_every_recorded_signal(coverage_run, tracking_run):
    for run, first in ((coverage_run, "Coverage"), (tracking_run, "Tracking")):
        bp = run.bp
        tabs = _tabs(bp)
        assert list(tabs)[:2] == [first, "Robots"]
        origins = {bp[v]["ViewBlueprint:space_origin"] for v in _views_under(bp, tabs["Robots"])}
        assert {"plots/speed", "plots/yaw_rate", "plots/wheel_speed", "plots/torque", "plots/command",
                "plots/est_error"} <= origins
        queries = [q for v in _views_under(bp, tabs["Robots"]) for q in bp[v + "/ViewContents"]["ViewContents:query"]]
        assert "+ /plots/command/s1/v" in queries or "+ /plots/command/r1/v" in queries


def test_plots_span_the_whole_run_with_legends_off_the_start(coverage_run, tracking_run):
    for run in (coverage_run, tracking_run):
        plots = _views(run.bp, "TimeSeries")
        assert len(plots) >= 10
        for v in plots:
            # A margin past the end, for the label of the last tick.
            assert run.bp[v + "/TimeAxis"]["TimeAxis:view_range"] == {
                "start": 0, "end": round(DURATION * (1 + R.TIME_AXIS_MARGIN) * 1e9)}
            assert 0.02 <= R.TIME_AXIS_MARGIN <= 0.1
            legend = run.bp[v + "/PlotLegend"]
            assert legend["PlotLegend:visible"] is False or legend["PlotLegend:corner"] != 1  # not over the start
    bp = coverage_run.bp
    for origin in ("plots/robot_distances", "plots/obstacle_distances"):
        assert bp[_view(bp, origin) + "/PlotLegend"]["PlotLegend:corner"] == 2  # right top, above the data
        lo, hi = bp[_view(bp, origin) + "/ScalarAxis"]["ScalarAxis:range"]
        assert lo == 0 and hi > 3.0 * 1.5  # room above R-hat for the legend
    assert bp[_view(bp, "plots/coverage_error") + "/ScalarAxis"]["ScalarAxis:range"] == [0.0, 1.05]
    t, e = scalar_series(coverage_run.path, "/plots/coverage_error")
    _, log_e = scalar_series(coverage_run.path, "/plots/coverage_error_log10")
    np.testing.assert_allclose(log_e, np.log10(e))


def test_the_viewer_opens_following_to_the_end(coverage_run, tracking_run):
    for run in (coverage_run, tracking_run):
        panel = run.bp["/time_panel"]
        assert panel["TimePanelBlueprint:play_state"] == 3  # Following: the cursor goes to the newest data
        assert panel["TimePanelBlueprint:timeline"] == "sim_time"


def test_one_colour_per_robot_everywhere(coverage_run):
    path, ids = coverage_run.path, ["r1", "r2", "r3"]
    seen = set()
    for i, rid in enumerate(ids):
        c = tuple(int(v) for v in R.robot_color(i))
        assert c not in seen
        seen.add(c)
        assert _color(path, f"/world/robots/{rid}/body", "Boxes3D:colors") == c
        assert _color(path, f"/world/trajectories/{rid}", "LineStrips3D:colors") == c
        for series in (f"speed/{rid}", f"yaw_rate/{rid}", f"command/{rid}/v", f"command/{rid}/omega", f"est_error/{rid}",
                       f"wheel_speed/{rid}/left", f"torque/{rid}/left"):
            assert _color(path, f"/plots/{series}", "SeriesLines:colors") == c, series
    assert _color(path, "/coverage/robots/r2/frame", "LineStrips3D:colors") == tuple(int(v) for v in R.robot_color(1))
    starts = _static(path, "/world/markers/start")["Points3D:colors"]
    assert [_rgb(v) for v in starts] == [tuple(int(v) for v in R.robot_color(i)) for i in range(3)]
    # Lines of a plot are told apart: pairs, robot-obstacle lines, the levels.
    for plot, names in (("robot_distances", ["r1-r2", "r1-r3", "r2-r3", "level_r", "level_R", "level_R_hat"]),
                        ("obstacle_distances", [f"{r}-{o}" for r in ids for o in ("o1", "o2")] + ["level_r", "level_R"])):
        colors = [_color(path, f"/plots/{plot}/{n}", "SeriesLines:colors") for n in names]
        assert min(sum(abs(p - q) for p, q in zip(a, b)) for k, a in enumerate(colors) for b in colors[k + 1:]) > 60, plot
        if plot == "robot_distances":  # pairs apart from the robots' own colours
            assert not set(colors) & seen
    labels = [_static(path, f"/plots/robot_distances/level_{n}")["SeriesLines:names"] for n in ("r", "R", "R_hat")]
    assert labels[0].startswith("r = 0.5 m") and labels[1].startswith("R = 1 m") and labels[2].startswith("R\u0302 = 3 m")
    markers = {_static(path, f"/plots/robot_distances/level_{n}")["SeriesPoints:markers"] for n in ("r", "R", "R_hat")}
    assert len(markers) == 3, "each level has its own marker"
    _, level = scalar_series(path, "/plots/robot_distances/level_R_hat")
    assert len(level) >= 3 and np.all(level == 3.0)
    end = _static(path, "/world/markers/end")
    assert "LineStrips3D:labels" not in end and "Points3D:labels" not in end


def test_heat_maps_sit_on_the_arena_with_a_colour_scale(coverage_run):
    path, mon = coverage_run.path, coverage_run.mon
    for ent in ("/coverage/global", "/coverage/robots/r2"):
        st = _static(path, ent)
        assert st["GridMap:colormap"] == 6  # viridis
        assert st["GridMap:cell_size"] == pytest.approx(mon.grid.spacing_m)
        np.testing.assert_allclose(st["GridMap:translation"][:2], [-mon.grid.spacing_m / 2] * 2)
    # As stored, the first row is the top of the map (largest y), as the viewer draws a GridMap.
    for chunk in RrdReader(str(path)).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/coverage/global" and "GridMap:data" in batch.schema.names:
            raw = np.asarray(batch.column(batch.schema.names.index("GridMap:data"))[0].values.flatten(), dtype=np.uint8)
            np.testing.assert_array_equal(raw.reshape(mon.heat.shape)[::-1], coverage_run.maps[0][1])
            break
    t, maps = heatmaps(path, "/coverage/global")
    assert len(maps) == len(coverage_run.maps) + 1  # and the final one at close
    for (t0, m0), ti, mi in zip(coverage_run.maps, t, maps):
        assert ti == pytest.approx(t0)
        np.testing.assert_array_equal(mi, m0)
    scale = _static(path, "/coverage/scale")
    assert scale["GridMap:colormap"] == 6
    labels = _static(path, "/coverage/scale/labels")["Points3D:labels"]
    assert labels[0] == "0" and labels[-2] == "40" and labels[-1] == "C* = 40"
    for v in _views(coverage_run.bp, "3D"):
        if coverage_run.bp[v].get("ViewBlueprint:display_name") == "Coverage (global map)":
            q = coverage_run.bp[v + "/ViewContents"]["ViewContents:query"]
            assert {"+ /coverage/global/**", "+ /coverage/scale/**", "+ /world/arena", "+ /world/axes"} <= set(q)
            break
    else:
        pytest.fail("no global map view")


def test_tracking_plots_have_their_references(tracking_run):
    path = tracking_run.path
    _, expected = scalar_series(path, "/plots/tracking/nees/expected")
    _, low = scalar_series(path, "/plots/tracking/nees/band_low")
    _, high = scalar_series(path, "/plots/tracking/nees/band_high")
    assert np.all(expected == 2.0) and np.all(low == pytest.approx(0.0506)) and np.all(high == pytest.approx(7.378))
    t, rho = scalar_series(path, "/plots/tracking/distance/rho")
    assert np.all(rho == 1.0) and t[-1] == pytest.approx(DURATION)
    assert _color(path, "/plots/tracking/trace", "SeriesLines:colors") != _color(
        path, "/plots/tracking/trace/planned", "SeriesLines:colors")
    for i, rid in ((1, "s1"), (2, "s2")):
        assert _color(path, f"/plots/tracking/distance/{rid}", "SeriesLines:colors") == tuple(int(v) for v in R.robot_color(i))
    view = _view(tracking_run.bp, "/world")
    assert view + "/ViewContents/overrides/world/tracking/estimate_trail/visualizers" in tracking_run.bp
    assert not any(k.startswith(view + "/ViewContents/overrides/world/tracking/estimate/") for k in tracking_run.bp)
    rows = entity_rows(path)
    assert rows["/world/tracking/estimate/ellipse"] == rows["/world/tracking/estimate"]
    # The NEES plot shows the whole band, and is the tallest: room for a label on each unit tick.
    bp, nees = tracking_run.bp, _view(tracking_run.bp, "plots/tracking/nees")
    lo, hi = bp[nees + "/ScalarAxis"]["ScalarAxis:range"]
    assert lo == 0 and R.NEES_BAND[1] < hi <= 8
    column = next(v for v in bp.values() if nees[1:] in v.get("ContainerBlueprint:contents", []))
    shares = column["ContainerBlueprint:row_shares"]
    assert shares[column["ContainerBlueprint:contents"].index(nees[1:])] == max(shares) > min(shares)


def test_robots_stand_at_their_initial_poses_from_t0(tracking_run):
    """At t = 0 (before the first recorded tick) the bodies are where the scenario puts them."""
    at_zero: dict[str, list] = {}
    for chunk in RrdReader(str(tracking_run.path)).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.startswith("/world/robots/") and "sim_time" in batch.schema.names:
            t = batch.column(batch.schema.names.index("sim_time")).to_numpy(zero_copy_only=False)
            xyz = batch.column(batch.schema.names.index("Transform3D:translation")).to_pylist()
            at_zero.setdefault(chunk.entity_path, []).extend(
                np.ravel(p)[:2] for ti, p in zip(t.astype("timedelta64[ns]").astype(np.int64), xyz) if ti == 0)
    for r in tracking_run.scn.robots:
        assert any(np.allclose(p, r.pose[:2]) for p in at_zero.get(f"/world/robots/{r.id}", [])), r.id


def test_an_ellipse_beyond_the_arenas_scale_is_not_drawn_but_its_size_is_written(coverage_run):
    # r3's sigma grows 0.1 m/s: its 3-sigma half axis passes half the 5 m arena's side at 8.3 s.
    path = coverage_run.path
    limit = R.ELLIPSE_MAX_ARENA_FRACTION * min(coverage_run.scn.arena.size_m)
    assert limit == 2.5
    t, halves = component_rows(path, "/world/estimates/r3/ellipse", "Ellipsoids3D:half_sizes")
    tn, names = component_rows(path, "/world/labels/r3", "Points3D:labels")
    # The name is logged at t = 0, then with every ellipse row from the first flush that needs a note.
    assert tn[0] == 0 and names[0] == ["r3"] and set(np.round(tn[1:], 6)) <= set(np.round(t, 6)) and tn[-1] == t[-1]
    name_at = dict(zip(np.round(tn, 6), names))
    for ti, half in zip(t, halves):
        major, name = 3 * 0.1 * ti, name_at.get(round(ti, 6), ["r3"])
        if major <= limit - 1e-6:
            assert len(half) == 1 and half[0][0] == pytest.approx(major, rel=1e-4) and name == ["r3"], ti
        elif major > limit + 1e-6:
            assert half == [] and name == [f"r3 (3\u03c3 {major:.1f} m)"], ti
    assert names[-1] == ["r3 (3\u03c3 3.6 m)"]
    # r1's stays within the arena's scale: drawn throughout, and its name never changes.
    _, halves = component_rows(path, "/world/estimates/r1/ellipse", "Ellipsoids3D:half_sizes")
    assert all(len(h) == 1 for h in halves)
    assert component_rows(path, "/world/labels/r1", "Points3D:labels")[1] == [["r1"]]
    # The view says what the rings are, and where the limit is.
    note = _static(path, "/world/notes/ellipses")["Points3D:labels"]
    assert "thesis filter's own covariance" in note and "wider than 2.5 m: not drawn" in note
    w, h = coverage_run.scn.arena.size_m
    eye = coverage_run.bp[_view(coverage_run.bp, "/world") + "/EyeControls3D"]
    assert eye["EyeControls3D:look_target"][1] > h / 2, "room above the arena for the note"


def test_robot_names_are_light_and_beside_the_body(coverage_run, tracking_run):
    for run in (coverage_run, tracking_run):
        path = run.path
        for i, r in enumerate(run.scn.robots):
            body = _static(path, f"/world/robots/{r.id}/body")
            assert "Boxes3D:labels" not in body, "a label on the body takes its colour: blue on blue"
            assert _static(path, f"/world/labels/{r.id}")["Points3D:show_labels"] is True
            assert component_rows(path, f"/world/labels/{r.id}", "Points3D:labels")[1][0] == [r.id]
            c, body_c = _color(path, f"/world/labels/{r.id}", "Points3D:colors"), tuple(int(v) for v in R.robot_color(i))
            assert sum(c) > sum(body_c) + 100, "lighter than the body"
            # The name follows the robot, below it: off its body and off the estimate drawn on it.
            t, pts = component_rows(path, f"/world/labels/{r.id}", "Points3D:positions")
            tt, xyz, _ = transforms(path, f"/world/robots/{r.id}")
            assert len(t) >= DURATION * run.scn.outputs.record_hz
            at = {round(a, 6): p for a, p in zip(tt, xyz)}
            for ti, p in list(zip(t, pts))[1::50]:  # t = 0 has the scenario's pose and the first tick's
                np.testing.assert_allclose(p[0], at[round(ti, 6)] + [0, -R.ROBOT_LABEL_OFFSET_M, 0.3], atol=1e-6)
    # The viewer hangs a label below its point: just off the body (half a diagonal, 0.125 m).
    assert np.hypot(*GEOMETRY.footprint_m) / 2 < R.ROBOT_LABEL_OFFSET_M < 0.25


def test_end_markers_stand_out_over_the_robot_that_ends_on_them(coverage_run):
    strips = _static(coverage_run.path, "/world/markers/end")  # logged at the end, on the timeline
    t, rows = component_rows(coverage_run.path, "/world/markers/end", "LineStrips3D:strips")
    assert not strips and t[-1] == pytest.approx(coverage_run.t_end)
    crosses = np.array(rows[-1])
    n = len(coverage_run.scn.robots)
    assert crosses.shape == (4 * n, 2, 3)  # an outline and a cross, two strokes each, per robot
    arm = np.linalg.norm(crosses[:, 1, :2] - crosses[:, 0, :2], axis=1) / 2
    assert np.all(arm > np.hypot(*GEOMETRY.footprint_m) / 2), "wider than a robot"
    assert np.all(crosses[:, :, 2] > 0.125), "above the body (0.125 m high)"
    _, radii = component_rows(coverage_run.path, "/world/markers/end", "LineStrips3D:radii")
    assert max(radii[-1]) > min(radii[-1]), "the outline is wider than the cross on it"


def test_tracking_goals_are_rings_above_the_sensors(tracking_run):
    t, rows = component_rows(tracking_run.path, "/world/tracking/goals/s1", "LineStrips3D:strips")
    ring = np.array(rows[-1][0])
    np.testing.assert_allclose(np.hypot(ring[:, 0] - 1.0, ring[:, 1] - 2.0), R.GOAL_RING_M, atol=1e-6)
    assert np.all(ring[:, 2] > 0.125)
    view = tracking_run.bp[_view(tracking_run.bp, "/world")]
    assert "goals (rings)" in view["ViewBlueprint:display_name"]
    query = tracking_run.bp[_view(tracking_run.bp, "/world") + "/ViewContents"]["ViewContents:query"]
    assert "- /world/estimates/s1/ellipse/**" in query  # the robots' rings: the ellipse here is the target's


def test_dashes_keep_their_pattern_across_segments():
    on, off = R.DASH_M
    a, b, c = np.zeros(3), np.array([0.25, 0.0, 0.0]), np.array([0.25, 0.3, 0.0])
    first, phase = R.dashed(a, b, 0.0)
    np.testing.assert_allclose([d[:, 0] for d in first], [[0, on], [on + off, 0.25]])
    assert phase == pytest.approx(0.25 - (on + off))
    second, _ = R.dashed(b, c, phase)
    # 0.05 m of the dash begun in the first segment, then a gap, then the next dash.
    np.testing.assert_allclose([d[:, 1] for d in second], [[0, on - phase], [on - phase + off, on - phase + off + on]])
    assert R.dashed(a, a, 0.03) == ([], 0.03)


def test_slam_dead_reckoning_is_dashed_and_its_error_plot_has_room(tmp_path):
    scn = load_scenario(ROOT / "scenarios/slam/multistep3.yaml", ["duration_s=10"])
    path = tmp_path / "recording.rrd"
    rec = R.Recorder(path, scn, GEOMETRY, "test")
    m = len(scn.slam.beacons)
    for k in range(9):
        t = 1.0 + k
        xy = np.array([4.0 + 0.25 * k, 2.0])
        mean = np.concatenate([[*xy, 0.0], np.ravel([b.position_m for b in scn.slam.beacons])])
        row = {"trace_per_state": 0.01, "robot_error_m": 0.05, "dead_reckoning_error_m": 0.1 * k, "nees": 3.0,
               "dof": 3 + 2 * m, "beacon_rms_error_m": 0.1, "objective": 0.01, "planned_steps": 1, "plan_time_s": 0.01}
        rec.add_slam(t, mean, 0.01 * np.eye(3 + 2 * m), [b.id for b in scn.slam.beacons], np.array([*(xy + [0, 0.1]), 0.0]),
                     np.array([[*xy, 0.0], [*(xy + 0.25), 0.0]]), row)
    rec.close(10.0)
    _, rows = component_rows(path, "/world/slam/dead_reckoning_trail", "LineStrips3D:strips")
    dashes = [np.array(d) for r in rows for d in r]
    lengths = [np.linalg.norm(d[1, :2] - d[0, :2]) for d in dashes]
    assert len(dashes) > 8 and max(lengths) == pytest.approx(R.DASH_M[0])
    drawn = sum(lengths) / (0.25 * 8)
    assert drawn == pytest.approx(R.DASH_M[0] / sum(R.DASH_M), abs=0.1), "drawn and left out in turn"
    _, est = component_rows(path, "/world/slam/estimate_trail", "LineStrips3D:strips")
    assert all(len(r) == 1 for r in est), "the estimate stays solid"
    bp = blueprint(path)
    assert "dead reckoning (grey, dashed)" in bp[_view(bp, "/world")]["ViewBlueprint:display_name"]
    column = next(v for v in bp.values() if _view(bp, "plots/slam/error")[1:] in v.get("ContainerBlueprint:contents", []))
    shares = column["ContainerBlueprint:row_shares"]
    k = column["ContainerBlueprint:contents"].index(_view(bp, "plots/slam/error")[1:])
    assert shares[k] == max(shares) > min(shares), "the error plot is the tallest"


def test_a_target_estimate_beyond_the_arenas_scale_is_a_note(tmp_path):
    scn = load_scenario(ROOT / "scenarios/tracking/two_sensors.yaml", ["duration_s=3"])
    path = tmp_path / "recording.rrd"
    rec = R.Recorder(path, scn, GEOMETRY, "test")
    for t, var in ((1.0, 1.0), (2.0, 0.01)):  # 3 sigma 3 m, then 0.3 m
        rec.add_track(t, np.array([2.0, 2.0]), np.diag([var, var]), 0.1, 2.0, var, {"s1": 1.0, "s2": 1.0})
    rec.close(3.0)
    _, halves = component_rows(path, "/world/tracking/estimate/ellipse", "Ellipsoids3D:half_sizes")
    _, notes = component_rows(path, "/world/tracking/estimate/ellipse/note", "Points3D:labels")
    assert [len(h) for h in halves] == [0, 1] and notes == [["3\u03c3 3.0 m, not drawn"], []]
