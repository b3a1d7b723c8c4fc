"""The thesis's coverage experiments on the full stack, short versions (25-30 s of sim time,
marked long: `pytest -m long`, which CI runs after `pytest`); the full-length ones are
tools/run_thesis.py and the slow-marked test. The short versions run in-process
(runtime.transport inprocess: the same nodes and datagrams, bit-identical to the UDP run for
every shipped scenario, tests/runtime/test_runtime_inprocess.py): these test the coverage,
not the sockets, and two of them at once fit 2 cores."""

from pathlib import Path

import numpy as np
import pytest

from testbed.recording.readback import entity_rows, heatmaps, scalar_series
from testbed.runner import run_scenario
from testbed.scenario import load_scenario

THESIS = Path(__file__).resolve().parents[2] / "scenarios" / "thesis"
INPROCESS = "runtime.transport=inprocess"


@pytest.mark.long
def test_exp1_short_run_is_safe_and_covers(tmp_path):
    scn = load_scenario(THESIS / "exp1.yaml", ["duration_s=25", INPROCESS])
    m = run_scenario(scn, tmp_path, progress=False)
    assert m["error"] is None
    assert m["contact_events"] == [], "a robot touched another robot or an obstacle"
    cov = m["coverage"]
    # After the start no pair (robots or robot-obstacle) was ever closer than r.
    assert cov["time_inside_r_s"] == 0.0
    for rid, r in m["robots"].items():
        assert r["min_distance_to_robot_m"] > 0.5 and r["min_distance_to_obstacle_m"] > 0.5, rid
        assert r["distance_travelled_m"] > 2.0, f"{rid} did not cover ground"
    assert 0.5 < cov["final_coverage_error"] < 0.95
    assert cov["time_to_satisfactory_s"] is None
    # The error only ever falls (coverage accumulates), and the figures exist.
    t, e = scalar_series(tmp_path / "recording.rrd", "/plots/coverage_error")
    assert e[0] > 0.99 and np.all(np.diff(e) <= 1e-12)
    rows = entity_rows(tmp_path / "recording.rrd")
    for ent in ("/coverage/global", "/plots/robot_distances/r1-r2", "/plots/obstacle_distances/r3-o2",
                "/plots/robot_distances/level_R_hat", "/world/markers/start", "/world/markers/end"):
        assert ent in rows, ent
    assert rows["/coverage/global"] >= 25 / scn.coverage.record_every_s  # one heat map per period
    assert (tmp_path / "summary.png").stat().st_size > 20_000
    # Each robot's own map, as its agent knew it: it came as COVERAGE_MAP at the same period, and after
    # merging with peers in proximity it holds what the team covered, not only its own track.
    glob = heatmaps(tmp_path / "recording.rrd", "/coverage/global")[1][-1]
    covered = glob > 0
    for rid in ("r1", "r2", "r3"):
        t_own, maps = heatmaps(tmp_path / "recording.rrd", f"/coverage/robots/{rid}")
        assert len(maps) >= 25 / scn.coverage.record_every_s and t_own[-1] > 24.9
        own = maps[-1] > 0
        assert own.shape == glob.shape
        assert (own & ~covered).sum() < 0.05 * own.sum(), f"{rid} covered cells the team never sensed"
        assert own.sum() > 0.8 * covered.sum(), f"{rid}'s map lacks what its peers covered"


@pytest.mark.long
def test_proximity_recovers_after_a_violation(tmp_path):
    # r3 starts 5.4 m from r1, beyond the proximity radius R-hat = 3 m: the proximity objective
    # must bring the pair back within R-hat, and keep it there.
    scn = load_scenario(THESIS / "exp1.yaml", ["duration_s=30", INPROCESS, "robots.r3.pose=[4.4, 4.4, -2.3]",
                                                "robots.r2.pose=[1.8, 0.6, 1.2]"])
    m = run_scenario(scn, tmp_path, progress=False)
    t, d13 = scalar_series(tmp_path / "recording.rrd", "/plots/robot_distances/r1-r3")
    assert d13[0] > 5.0
    back = np.flatnonzero(d13 < 3.0)
    assert back.size, "the pair never came back within R-hat"
    assert t[back[0]] < 25.0
    assert m["coverage"]["time_pair_beyond_R_hat_s"] < 25.0
    assert m["contact_events"] == []


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exp4.yaml", "exp4_text_peak.yaml"])
def test_exp4_reaches_satisfactory_coverage(testbed_run, name):
    """Thesis: e < 0.001 at T = 489.936 s (the listing's peak 1/10; the text's 1/5 in about half
    that), no contact: the scenarios' own expectations. Minutes of wall time: `pytest -m slow`."""
    result = testbed_run(THESIS / name)
    print(f"{name}: e < 0.001 at {result.metric('coverage.time_to_satisfactory_s')} s (thesis: 489.936 s)")
    assert result.passed and result.metrics["expectations"]["skipped"] == 0, result.report()
