"""What a person sees in the viewer, checked without one: the recording and its blueprint read
back with the SDK. Synthetic runs (no simulator), a few hundred ticks each."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from rerun.chunk import RrdReader

from testbed.coverage.grid import Grid
from testbed.recording import recorder as R
from testbed.recording.readback import blueprint, entity_rows, heatmaps, scalar_series, static_components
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
            assert run.bp[v + "/TimeAxis"]["TimeAxis:view_range"] == {"start": 0, "end": int(DURATION * 1e9)}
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
