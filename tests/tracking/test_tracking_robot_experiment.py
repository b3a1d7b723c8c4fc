"""The paper's robot experiment (Z section VII) on the full stack: simulator-synthesised
measurements over UDP, the fusion centre's EKF + GSR every 0.5 s, GOALs to the sensor robots."""

import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from testbed.recording.readback import entity_rows, scalar_series
from testbed.runner import run_scenario
from testbed.runtime.tracking_link import MeasurementSource
from testbed.scenario import ScenarioError, load_scenario

SCN = Path(__file__).resolve().parents[2] / "scenarios" / "tracking" / "two_sensors.yaml"


@pytest.fixture(scope="module")
def run30(tmp_path_factory):
    # In-process (the same nodes and datagrams, bit-identical to UDP: test_runtime_inprocess.py);
    # the repeatability test below runs the UDP stack against it.
    out = tmp_path_factory.mktemp("two_sensors")
    return out, run_scenario(load_scenario(SCN, ["runtime.transport=inprocess"]), out, progress=False)


@pytest.mark.long
def test_error_falls_below_a_decimetre_and_stays(run30):
    out, m = run30
    assert m["error"] is None and m["contact_events"] == []
    tr = m["tracking"]
    assert tr["estimates"] == 60  # one per 0.5 s
    t, e = scalar_series(out / "recording.rrd", "/plots/tracking/error")
    assert e[0] > 0.2  # the paper's 0.28 m start
    below = np.flatnonzero(e < 0.1)
    assert below.size and t[below[0]] < 5.0
    assert np.all(e[below[0]:] < 0.1), "the error came back above 0.1 m"
    assert tr["final_error_m"] < 0.1
    # Paper: steady-state standard deviation about 0.02 m per axis.
    assert all(0.018 < s < 0.025 for s in tr["steady_state_sigma_m"])  # q = 1e-4 (1e-3: 0.027)


@pytest.mark.long
def test_estimate_is_consistent(run30):
    _, m = run30
    tr = m["tracking"]
    assert 0.5 < tr["mean_nees"] < 4.0  # 2 for a consistent 2-D estimate
    assert tr["inside_3sigma_fraction"] >= 0.9  # paper: the truth inside the 3-sigma ellipse


@pytest.mark.long
def test_sensors_follow_the_plan_and_keep_their_distance(run30):
    out, m = run30
    rows = entity_rows(out / "recording.rrd")
    for rid in ("s1", "s2"):
        assert rows[f"/world/tracking/goals/{rid}"] >= 55
        assert m["robots"][rid]["distance_travelled_m"] > 1.0, f"{rid} did not move"
        # rho holds about the true target: the keep-out about the prediction has margins for
        # the prediction's error (3 sigma) and for the robots' lag behind their goals.
        assert m["tracking"]["min_distance_to_target_m"][rid] >= m["tracking"]["rho_m"][rid]
    for ent in ("/world/tracking/estimate", "/world/tracking/estimate/ellipse", "/plots/tracking/trace",
                "/plots/tracking/nees", "/plots/tracking/distance/s2"):
        assert ent in rows, ent
    assert (out / "summary.png").stat().st_size > 20_000  # the paper's figures in one picture
    _, d2 = scalar_series(out / "recording.rrd", "/plots/tracking/distance/s2")
    # The optimum is on the keep-out circle: rho plus its margins (3 sigma, about 0.1 m, and the lag).
    assert 1.0 < np.median(d2[30:]) < 1.25


@pytest.mark.long
def test_lockstep_run_is_repeatable(run30, tmp_path):
    # ... over UDP processes too: the first 8 s of the in-process 30 s run, to the bit.
    out, m = run30
    short = run_scenario(load_scenario(SCN, ["duration_s=8"]), tmp_path, progress=False)
    t_long, e_long = scalar_series(out / "recording.rrd", "/plots/tracking/error")
    t_short, e_short = scalar_series(tmp_path / "recording.rrd", "/plots/tracking/error")
    n = len(t_short)
    assert n == 16
    np.testing.assert_array_equal(t_short, t_long[:n])
    np.testing.assert_array_equal(e_short, e_long[:n])
    assert short["tracking"]["initial_error_m"] == m["tracking"]["initial_error_m"]


def test_measurements_respect_range_and_noise():
    scn = load_scenario(SCN, ["robots.s2.tracking.range_m=1.0", "robots.s1.tracking.measures=bearing"])
    src = MeasurementSource(scn, np.random.default_rng(0))
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, -math.pi / 2], [0.5, 0.0, math.pi]])
    ranges, bearings = [], []
    for k in range(400):
        ms = {m.sensor_index: m for m in src.measure(k, 0.0, poses)}
        assert ms[1].range_m is None and ms[2].range_m is not None
        bearings.append(ms[1].bearing_rad)
        ranges.append(ms[2].range_m)
    # s1 faces the target (bearing 0) from 2 m; s2 sees it at 0.5 m, dead ahead.
    assert abs(np.mean(bearings)) < 0.01 and 0.04 < np.std(bearings) < 0.06
    assert abs(np.mean(ranges) - 0.5) < 0.01 and 0.04 < np.std(ranges) < 0.06
    far = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [3.0, 0.0, 0.0]])
    ms = {m.sensor_index: m for m in src.measure(0, 0.0, far)}
    assert ms[2].range_m is None and ms[2].bearing_rad is None  # beyond its 1 m range: not detected


@pytest.mark.parametrize("override, message", [
    ("tracking.fusion=target", "tracking.fusion"),
    ("tracking.period_s=0.505", "tracking.period_s"),
    ("robots.s2.agent.params.v_max_mps=0.3", "v_max_mps"),
    ("robots.s2.drive=idle", "drive"),
    ("tracking.p0_diag=[1, 1, 0]", "p0_diag"),
    ("tracking.target=s2", "must have role target"),
])
def test_bad_tracking_setup_is_rejected(override, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(SCN, [override])
