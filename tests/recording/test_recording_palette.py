"""summary.png and the viewer draw the same things in the same colours: each figure's lines are
read from the matplotlib figure as it is saved, and set against the colours the recorder logs
for the same robots, pairs, estimates and beacons (read back from the recording)."""

from pathlib import Path
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from testbed.coverage.grid import Grid
from testbed.recording import palette
from testbed.recording import recorder as R
from testbed.recording.readback import static_components
from testbed.recording.slam_summary import draw_path_and_beacons, write_slam_summary
from testbed.recording.summary import write_summary
from testbed.recording.tracking_summary import write_tracking_summary
from testbed.scenario import load_scenario
from testbed.slam.scoring import SlamScore
from testbed.tracking.metrics import TrackingMetrics

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[2]
GEOMETRY = SimpleNamespace(footprint_m=(0.2, 0.15))


@pytest.fixture
def saved(monkeypatch):
    """The figures summary.png is drawn on, as they are saved (nothing is written)."""
    figs = []
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: figs.append(self))
    return figs


def _viewer(tmp_path, scn, coverage=None) -> dict:
    """The static colours the recorder logs for `scn`: {entity: (r, g, b)} (first colour)."""
    path = tmp_path / "recording.rrd"
    R.Recorder(path, scn, GEOMETRY, "test", coverage=coverage).close(0.0)
    out = {}
    for entity, comps in static_components(path).items():
        for name, v in comps.items():
            if name.endswith(":colors"):
                v = v[0] if isinstance(v, list) else v
                out[entity] = ((v >> 24) & 255, (v >> 16) & 255, (v >> 8) & 255)
    return out


def _lines(ax) -> dict:
    """{legend label: (r, g, b)} of an axes' lines."""
    return {ln.get_label(): tuple(round(255 * c) for c in to_rgb(ln.get_color())) for ln in ax.lines}


class Monitor:
    """What the recorder and summary.png read of a CoverageMonitor, over a 2 s run."""

    def __init__(self, scn):
        self.ids = [r.id for r in scn.robots]
        self.obstacle_ids = [o.id for o in scn.obstacles]
        self.pairs = [(i, j) for i in range(len(self.ids)) for j in range(i + 1, len(self.ids))]
        self.r, self.R, self.R_hat, self.satisfactory, self.error = 0.5, 1.0, 3.0, 0.001, 0.9
        n = 20
        self.grid = Grid(n_rows=n, n_cols=n, spacing_m=scn.arena.size_m[0] / n, origin_m=(0.0, 0.0))
        self.global_map = SimpleNamespace(map=SimpleNamespace(values=np.zeros((n, n)), c_star=40.0))
        self.series_t = list(np.linspace(0.0, 2.0, 21))
        self.series_xy = [np.array([r.pose[:2] for r in scn.robots]) + 0.1 * t for t in self.series_t]
        self.series_pairs = [np.ones(len(self.pairs)) for _ in self.series_t]
        self.series_obst = [np.ones(len(self.ids) * len(self.obstacle_ids)) for _ in self.series_t]
        self.series_e = [1.0 - 0.05 * t for t in self.series_t]

    def pair_names(self):
        return [f"{self.ids[i]}-{self.ids[j]}" for i, j in self.pairs]

    def obstacle_names(self):
        return [f"{rid}-{oid}" for rid in self.ids for oid in self.obstacle_ids]

    def heat_u8(self):
        return np.zeros((self.grid.n_rows, self.grid.n_cols), dtype=np.uint8)


def test_the_palette_is_the_recorders():
    assert R.robot_color is palette.robot_color and R.shade is palette.shade and R.pair_color is palette.pair_color
    assert (R.ESTIMATE_COLOR, R.PLANNED_COLOR, R.BEACON_COLOR) == (palette.ESTIMATE, palette.PLANNED, palette.BEACON)
    assert {k: v[0] for k, v in R.LEVELS.items()} == palette.LEVELS
    robots = [tuple(palette.robot_color(i)) for i in range(len(palette.ROBOTS))]
    assert len(set(robots)) == len(robots) and not set(robots) & {tuple(palette.pair_color(k)) for k in range(10)}
    assert palette.mpl([255, 0, 51]) == (1.0, 0.0, 0.2)


def test_a_coverage_summary_has_the_viewers_colours(tmp_path, saved):
    scn = load_scenario(ROOT / "scenarios/thesis/exp1.yaml", ["duration_s=2"])
    mon = Monitor(scn)
    viewer = _viewer(tmp_path, scn, coverage=mon)
    write_summary(tmp_path / "summary.png", mon, scn)
    paths, pairs, obstacles = (_lines(a) for a in saved[-1].axes[:3])
    for rid in mon.ids:
        assert paths[rid] == viewer[f"/world/trajectories/{rid}"], rid
    for name in mon.pair_names():
        assert pairs[name] == viewer[f"/plots/robot_distances/{name}"], name
    for name in mon.obstacle_names():
        assert obstacles[name] == viewer[f"/plots/obstacle_distances/{name}"], name
    for name in ("r", "R", "R_hat"):
        value = {"r": 0.5, "R": 1.0, "R_hat": 3.0}[name]
        assert pairs[f"{name} = {value:g} m"] == viewer[f"/plots/robot_distances/level_{name}"], name
    assert saved[-1].get_facecolor()[:3] == pytest.approx(palette.mpl(palette.BACKGROUND), abs=1e-3)


def test_a_tracking_summary_has_the_viewers_colours(tmp_path, saved):
    scn = load_scenario(ROOT / "scenarios/tracking/two_sensors.yaml", ["duration_s=2"])
    viewer = _viewer(tmp_path, scn)
    m = TrackingMetrics(["s1", "s2"])
    for k in range(5):
        m.add(0.5 * k, [1.0 + 0.1 * k, 1.0], np.diag([0.01, 0.02]), [1.02 + 0.1 * k, 1.0],
              np.array([[1.2, 2.7 - 0.1 * k], [3.3, 1.2]]))
    write_tracking_summary(tmp_path / "summary.png", m, {"s1": 1.0, "s2": 1.0}, "t", [r.id for r in scn.robots], "target")
    paths, error = _lines(saved[-1].axes[0]), _lines(saved[-1].axes[1])
    distances = _lines(saved[-1].axes[3])
    assert paths["target (truth)"] == viewer["/world/trajectories/target"]
    assert paths["estimate"] == paths["3-sigma (last)"] == viewer["/world/tracking/estimate"]
    assert list(error.values()) == [viewer["/plots/tracking/error"]]
    for rid in ("s1", "s2"):
        assert paths[rid] == distances[rid] == viewer[f"/world/trajectories/{rid}"] == viewer[f"/plots/tracking/distance/{rid}"]
    assert paths["s1"] != paths["target (truth)"], "s1 is robot 1, not robot 0"


def test_a_slam_summary_has_the_viewers_colours(tmp_path, saved):
    scn = load_scenario(ROOT / "scenarios/slam/multistep3.yaml", ["duration_s=5"])
    viewer = _viewer(tmp_path, scn)
    b = np.array([x.position_m for x in scn.slam.beacons])
    score = SlamScore(b, [x.id for x in scn.slam.beacons])
    for k in range(4):
        pose = np.array([4.0 + 0.25 * k, 2.0, 0.0])
        mean = np.concatenate([pose + 0.01, b.ravel() + 0.02])
        score.add(k, 2.0 + k, [0, 1, 2], mean, 0.01 * np.eye(9), pose, pose + [0, 0.02 * k, 0], 0.01, 0.01, [0] * k)
    write_slam_summary(tmp_path / "summary.png", score, np.array(score.true_poses), scn)
    path, trace, errors = (_lines(a) for a in saved[-1].axes)
    assert path["true path"] == viewer[f"/world/trajectories/{scn.robots[scn.slam_index].id}"]
    assert path["estimated"] == viewer["/world/slam/estimate_trail"] == viewer["/world/slam/estimate/beacons/ellipses"]
    assert path["dead reckoning"] == viewer["/world/slam/dead_reckoning_trail"]
    assert path["beacons"] == viewer["/world/slam/beacons"]
    assert trace["tr(P)/M"] == viewer["/plots/slam/trace_per_state"]
    assert trace["plan's prediction (horizon end)"] == viewer["/plots/slam/trace_per_state/planned"]
    assert errors["robot, SLAM"] == viewer["/plots/slam/error/slam"]
    assert errors["robot, dead reckoning"] == viewer["/plots/slam/error/dead_reckoning"]
    assert errors["beacons (RMS)"] == viewer["/plots/slam/beacon_rms_error"]
    # The paper's Fig. 1 panel (tools/reproduce_slam.py) draws in the same colours.
    fig = Figure()
    draw_path_and_beacons(fig.subplots(), score.true_poses, score.est_poses, b, b, np.tile(0.01 * np.eye(2), (3, 1, 1)))
    assert _lines(fig.axes[0])["true path"] == tuple(int(v) for v in palette.robot_color(0))
