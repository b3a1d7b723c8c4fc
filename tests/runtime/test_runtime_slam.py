"""Active SLAM on the full stack: the simulator's beacon measurements, the SLAM agent's core tick
by tick, and whole runs (real processes, PyBullet, UDP) scored against the truth."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from runtime_helpers import ROOT
from testbed.protocol import BeaconsMsg, CommandMsg, SensorMsg, SlamEstimateMsg
from testbed.runtime import slam_link
from testbed.runtime.config import mocap_transform
from testbed.scenario import load_scenario

SLAM = ROOT / "scenarios" / "slam"


def test_beacons_are_measured_from_the_true_pose_with_the_configured_noise():
    scn = load_scenario(SLAM / "multistep7.yaml", ["slam.max_range_m=3.0", "slam.fov_rad=3.0"])
    src = slam_link.BeaconSource(scn, np.random.default_rng(1))
    truth = np.array([[3.0, 1.0, 0.4]])
    b = slam_link.beacons_xy(scn)
    d = b - truth[0, :2]
    r, th = np.hypot(*d.T), (np.arctan2(d[:, 1], d[:, 0]) - 0.4 + np.pi) % (2 * np.pi) - np.pi
    visible = (r <= 3.0) & (r >= 0.5) & (np.abs(th) <= 1.5)
    assert src.measure(250, 2.5, truth) is None        # no mission step at tick 250
    msgs = [src.measure(200, 2.0, truth) for _ in range(2000)]
    assert {o[0] for o in msgs[0].observations} == set(np.flatnonzero(visible))
    z = np.array([[o[1:] for o in m.observations] for m in msgs])  # (runs, seen, 2)
    err = z - np.column_stack([r[visible], th[visible]])
    np.testing.assert_allclose(err.mean(axis=0), 0.0, atol=4 * 0.25 / math.sqrt(2000))
    np.testing.assert_allclose(err[..., 0].std(axis=0), 0.25, rtol=0.08)
    np.testing.assert_allclose(err[..., 1].std(axis=0), math.radians(1.0), rtol=0.08)


def _core(scn, index=0):
    from testbed.control.registry import create
    from testbed.runtime.agent_core import SlamAgentCore
    from testbed.scenario.plugins import setup_for
    controller = create("slam", setup=setup_for(scn, index, np.random.default_rng(0)))
    return SlamAgentCore(index, controller, mocap_transform(scn), slam_link.onboard(scn, index), slam_link.schedule(scn),
                         counts_per_m=scn.robots[index].model.encoder.counts_per_m)


def test_the_slam_agent_stands_still_maps_at_step_0_plans_and_stops_after_the_last_step():
    """Driven tick by tick: a robot standing still (odometry says so), the simulator's BEACONS at
    the step ticks, mocap packets ignored."""
    scn = load_scenario(SLAM / "greedy3.yaml", ["duration_s=4.5"])
    core = _core(scn)
    sched = slam_link.schedule(scn)
    src = slam_link.BeaconSource(scn, np.random.default_rng(0))
    truth = np.array([scn.robots[0].pose])
    assert (sched.first_tick, sched.steps) == (200, 2)
    commands, reports = [], []
    for k in range(450):
        t = k / 100
        b = src.measure(k, t, truth)
        if b is not None:
            core.on_beacons(b)
        core.on_beacons(BeaconsMsg(1, k, t, ((0, 1.0, 0.0),)))   # another robot's: not used
        core.on_mocap(object())
        cmd, state, tel = core.on_sensor(SensorMsg(0, k, t, 0, 0, (0.0,) * 10))
        commands.append(cmd)
        reports += core.outbox
        assert tel.robot_index == 0 and math.isnan(tel.mocap_x_m)  # no mocap in the filter
    assert core.mocap_ignored == 450
    # Calibrating for settle_s = 2 s; the calibration ends at tick 200, step 0's tick.
    assert all(c.halted for c in commands[:200]) and not commands[200].halted
    assert [type(r) for r in reports] == [SlamEstimateMsg] * 3
    assert [r.step for r in reports] == [0, 1, 2] and [r.tick for r in reports] == [200, 300, 400]
    assert reports[0].beacon_ids == (0, 1, 2)                    # every beacon mapped at step 0
    assert [len(r.planned_turn_rates_radps) for r in reports] == [1, 1, 0]  # greedy: one step; none at the end
    g = reports[0].planned_turn_rates_radps[0]
    c = commands[200]                                           # the plan acts from tick 200 on
    assert isinstance(c, CommandMsg) and c.v_mps == 0.25 and c.omega_radps == pytest.approx(g, abs=1e-9)
    assert commands[-1].v_mps == 0.0 and commands[-1].omega_radps == 0.0   # after the last step
    assert core.unscheduled_beacons == 0
    # Standing still, each update shrinks the beacons' uncertainty.
    assert reports[2].matrix()[3, 3] < reports[1].matrix()[3, 3] < reports[0].matrix()[3, 3]


# ------------------------------------------------------------------ whole runs


def _run(launch, scenario, *extra):
    proc, out = launch(scenario, *extra)
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr.decode()[-3000:]
    return json.loads((out / "metrics.json").read_text()), out


def test_a_short_full_stack_run_is_consistent_and_beats_dead_reckoning(launch):
    """10 s (8 steps): the gyro is made worse (its calibration leaves a larger bias) and the
    filter told so, so that dead reckoning drifts within the run; the beacons must hold the
    estimate well below that drift, and the filter's own covariance must account for its errors."""
    m, out = _run(launch, SLAM / "multistep3.yaml", "--duration", "10", "--set",
                  "robot_model.gyro.noise_density_radps_rthz=0.03", "--set", "slam.sigma_turn_rate_radps=0.06")
    s = m["slam"]
    assert (s["steps"], s["reports"], s["reports_rejected"], s["beacons_mapped"]) == (7, 8, 0, 3)
    assert s["beacon_datagrams_sent"] == 8
    a = m["robots"]["r0"]["agent"]
    assert a["deadline_misses"] == 0 and a["mocap_packets_received"] == 0
    # Consistent: the NEES of the whole state (9 states) below its chi-square 99 % point at every
    # step, and its mean near the dimension (1 per state; 2 allows for the short run).
    assert s["nees_inside_99_fraction"] == 1.0, s
    assert s["nees_per_state_mean"] < 2.0, s
    # Better than dead reckoning, by a margin, at the end and over the run.
    assert s["robot_final_error_m"] < 0.5 * s["dead_reckoning_final_error_m"], s
    assert s["robot_rms_error_m"] < s["dead_reckoning_rms_error_m"], s
    assert s["beacon_rms_error_m"] < 0.3
    assert s["plan_time_per_step_s"]["steps_planned"] == 7
    assert (out / "summary.png").stat().st_size > 10_000
    from testbed.recording.readback import entity_rows
    rows = entity_rows(out / "recording.rrd")
    for ent in ("/world/slam/beacons", "/world/slam/estimate/beacons", "/world/slam/estimate/beacons/ellipses",
                "/world/slam/plan", "/plots/slam/trace_per_state", "/plots/slam/nees_per_state",
                "/plots/slam/error/dead_reckoning"):
        assert ent in rows, f"{ent} missing from the recording"
    assert rows["/plots/slam/trace_per_state"] >= 8


@pytest.mark.slow  # minutes on 2 cores; CI checks the 10 s versions of every SLAM scenario (testbed test)
def test_the_full_fifty_step_mission_and_a_repeatable_lockstep_run(launch, tmp_path):
    m, _ = _run(launch, SLAM / "multistep3.yaml")
    s = m["slam"]
    assert (s["steps"], s["reports"], s["reports_rejected"]) == (50, 51, 0)
    assert m["robots"]["r0"]["agent"]["deadline_misses"] == 0
    assert s["robot_rms_error_m"] < s["dead_reckoning_rms_error_m"]
    assert s["nees_per_state_mean"] < 2.0 and s["nees_inside_99_fraction"] >= 0.9, s
    # The robot is still inside the 8 m arena.
    x, y, _ = m["final_poses"]["r0"]
    assert 0.0 < x < 8.0 and 0.0 < y < 8.0
    proc, out = launch(SLAM / "multistep3.yaml", "--duration", "6", out=tmp_path / "a")
    proc.communicate(timeout=300)
    proc, out2 = launch(SLAM / "multistep3.yaml", "--duration", "6", out=tmp_path / "b")
    proc.communicate(timeout=300)
    a, b = (json.loads((d / "metrics.json").read_text()) for d in (out, out2))
    assert a["final_poses"] == b["final_poses"]
    for key in ("final_trace_per_state", "robot_rms_error_m", "nees_mean", "final_beacons"):
        assert a["slam"][key] == b["slam"][key], key
