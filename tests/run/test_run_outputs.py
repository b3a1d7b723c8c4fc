"""End to end through the command line: outputs, recording contents, Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "drive_demo.yaml"


def run_cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "testbed.cli", *args], capture_output=True, text=True, cwd=ROOT, **kw)


from progress_helpers import SimClock
from testbed.recording.readback import entity_rows as read_entities


def test_run_writes_recording_metrics_and_resolved_scenario(tmp_path):
    out = tmp_path / "run"
    res = run_cli("run", str(DEMO), "--out", str(out), "--duration", "3", "--no-progress", "--set", "robots.r1.pose=[4, 1, 0]")
    assert res.returncode == 0, res.stderr
    brief = json.loads(res.stdout)  # stdout is machine-readable: nothing else is printed there
    assert brief["sim_time_s"] == 3.0 and not brief["interrupted"]
    m = json.loads((out / "metrics.json").read_text())
    for key in ("sim_time_s", "wall_time_s", "real_time_factor", "physics_hz"):
        assert key in m
    assert m["physics_hz"] == 1000 and m["real_time_factor"] > 0
    r0 = m["robots"]["r0"]
    # r0 drives 0.4 m/s for 3 s (minus the spin-up).
    assert 1.0 < r0["distance_travelled_m"] < 1.25
    assert 0.38 < r0["peak_speed_mps"] < 0.45
    assert 0.0 <= r0["torque_limit_fraction"] <= 1.0
    assert r0["min_distance_to_robot_m"] > 0 and r0["min_distance_to_obstacle_m"] > 0
    resolved = yaml.safe_load((out / "scenario.resolved.yaml").read_text())
    assert resolved["duration_s"] == 3.0 and resolved["robots"][1]["pose"] == [4.0, 1.0, 0.0]
    assert resolved["robots"][0]["model"]["motor"]["stall_torque_nm"] == 0.25  # defaults spelled out

    rows = read_entities(out / "recording.rrd")
    for ent in ("/world/arena", "/world/obstacles", "/world/robots/r0", "/world/robots/r0/body",
                "/world/trajectories/r2", "/world/trajectories/r2/path",
                "/plots/speed/r1", "/plots/wheel_speed/r0/left", "/plots/torque/r2/right"):
        assert ent in rows, f"{ent} missing from the recording"
    # 3 s at the default 50 Hz record rate.
    assert rows["/plots/speed/r1"] >= 150
    from rerun.chunk import RrdReader
    reader = RrdReader(str(out / "recording.rrd"))
    assert [s.application_id for s in reader.recordings()] == ["testbed_drive_demo"]
    assert reader.blueprints(), "the layout blueprint travels with the recording"


def test_rerunning_the_resolved_scenario_reproduces_the_run(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert run_cli("run", str(DEMO), "--out", str(a), "--duration", "2", "--no-progress").returncode == 0
    assert run_cli("run", str(a / "scenario.resolved.yaml"), "--out", str(b), "--no-progress").returncode == 0
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    assert ma["final_poses"] == mb["final_poses"]
    assert ma["robots"] == mb["robots"]


def test_ctrl_c_leaves_a_readable_recording_and_metrics(tmp_path):
    """Started the way `cmd &` in a script starts it, with SIGINT inherited as ignored: the run
    installs its own handler, so Ctrl-C still ends it cleanly."""
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "testbed.cli", "run", str(DEMO), "--out", str(out),
                             "--duration", "600", "--set", "outputs.flush_every_s=1"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        clock = SimClock(proc)
        clock.wait_past(1.5)  # past the first flush of the recording
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
        stderr = clock.stderr_text()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["interrupted"] is True and 0 < m["sim_time_s"] < 600
    rows = read_entities(out / "recording.rrd")
    assert "/world/trajectories/r0/path" in rows and rows.get("/plots/speed/r0", 0) > 0
    check = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(out / "recording.rrd")],
                           capture_output=True, text=True, env={**os.environ, "RERUN_ANALYTICS": "0"})
    assert check.returncode == 0, check.stderr


def test_an_earlier_run_is_kept_unless_overwrite_and_then_cleared(tmp_path):
    from testbed.cli import main
    out = tmp_path / "run"
    args = ["run", str(DEMO), "--out", str(out), "--duration", "0.2", "--no-progress"]
    assert main(args) == 0
    (out / "summary.png").write_bytes(b"stale figure of an earlier run")
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    assert main(args) == 2
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before, "the refused run changed nothing"
    assert main([*args, "--overwrite"]) == 0
    assert not (out / "summary.png").exists(), "an earlier run's file is not passed off as this run's"
    assert json.loads((out / "metrics.json").read_text())["sim_time_s"] == pytest.approx(0.2)


def test_warnings_are_printed_stored_and_fail_a_strict_run(tmp_path, capsys):
    from testbed.cli import main
    args = ["run", str(DEMO), "--duration", "0.2", "--no-progress", "--set", "coverage.enabled=true"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "warnings (1):" in err and "no robot runs the coverage controller" in err
    assert json.loads((tmp_path / "a" / "metrics.json").read_text())["warnings"] == [
        line.removeprefix("  - ") for line in err.splitlines() if line.startswith("  - ")]
    assert main([*args, "--out", str(tmp_path / "b"), "--strict"]) == 4
    assert main(["run", str(DEMO), "--duration", "0.2", "--no-progress", "--strict", "--out", str(tmp_path / "c")]) == 0
    assert json.loads((tmp_path / "c" / "metrics.json").read_text())["warnings"] == []


def test_bad_scenario_exits_2_with_the_field_named(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("robots: [{id: r0, pose: [1, 2]}]\n")
    res = run_cli("run", str(f), "--out", str(tmp_path / "o"))
    assert res.returncode == 2
    assert "robots[0].pose: expected [x, y, yaw], got 2 numbers" in res.stderr
    assert not (tmp_path / "o").exists(), "nothing is written for a scenario that does not validate"
    res = run_cli("validate", str(DEMO), str(f))
    assert res.returncode == 2 and "drive_demo.yaml: ok" in res.stdout


# Scenarios with an external robot need an outside program: tests/runtime drives those.
SCENARIOS = sorted(p for p in (ROOT / "scenarios").rglob("*.yaml") if "drive: external" not in p.read_text())
# One of each kind of run runs here; CI runs every shipped scenario on its own expectations
# (`testbed test scenarios --duration 10`, after pytest), so the variants are not run twice.
KINDS = [ROOT / "scenarios" / k for k in ("drive_demo.yaml", "thesis/exp1.yaml", "tracking/two_sensors.yaml",
                                          "slam/multistep3.yaml", "runtime/mocap_link_fault.yaml")]


@pytest.mark.parametrize("path", SCENARIOS, ids=[str(p.relative_to(ROOT / "scenarios")) for p in SCENARIOS])
def test_every_shipped_scenario_validates_and_states_what_it_shows(path):
    from testbed.scenario import load_scenario
    assert load_scenario(path).expect, f"{path.name}: every shipped scenario states what it shows (expect:)"


@pytest.mark.parametrize("path", KINDS, ids=[str(p.relative_to(ROOT / "scenarios")) for p in KINDS])
def test_each_kind_of_shipped_scenario_runs_headless(tmp_path, path):
    from testbed.runner import run_scenario
    from testbed.scenario import load_scenario
    from testbed.expectations.catalogue import metric_paths
    from testbed.expectations.evaluate import flatten_metrics
    scn = load_scenario(path, ["duration_s=0.5"])
    m = run_scenario(scn, tmp_path, progress=False)
    assert m["sim_time_s"] == pytest.approx(0.5) and not m["interrupted"] and m["error"] is None
    assert (tmp_path / "recording.rrd").stat().st_size > 0
    # What expectations may name (validated before a run) is what a run writes.
    written = set(flatten_metrics({k: v for k, v in m.items() if k != "expectations"}))
    catalogue = metric_paths(scn)
    # What a run has only once it has estimates (none in 0.5 s) or has seen a beacon.
    maybe = {p for p in catalogue if p.startswith("slam.final_beacons.")
             or p.startswith("tracking.") and m["tracking"]["estimates"] == 0
             or p.startswith("slam.") and m["slam"]["steps"] == 0}
    assert written <= catalogue, sorted(written - catalogue)
    assert catalogue - maybe <= written, sorted(catalogue - maybe - written)


def test_push_contest_the_stronger_motor_wins(testbed_run):
    # The scenario's expectations: they meet, the weak one is pushed back 0.3 m past the meeting
    # point (x = 2.5 + 0.15 + 0.3), its motor at its limit.
    result = testbed_run(ROOT / "scenarios" / "push_contest.yaml")
    assert result.passed, result.report()
    events = result.metrics["contact_events"]
    # They meet near the middle (x = 2.5, at about t = 3 s), robot against robot.
    assert events[0]["kind"] == "robot-robot" and 2.9 < events[0]["t_s"] < 3.1
    assert result.metric("final_poses.strong.0") > 2.5 - 0.15 + 0.3


def test_time_outside_the_arena_and_how_far(testbed_run):
    # A robot 0.5 m from the arena's right edge drives out at 0.3 m/s: it crosses x = 5 m at about
    # 1.7 s (0.5 m, plus the 0.1 s it takes to reach speed) and ends 0.4 m beyond the edge at 3 s.
    result = testbed_run({
        "name": "leaves", "duration_s": 3.0, "outputs": {"recording": False},
        "robots": [{"id": "r0", "pose": [4.5, 2.5, 0.0], "script": [[10, 0.3, 0.0]]},
                   {"id": "r1", "pose": [1.0, 1.0, 0.0], "drive": "idle"}],
        "expect": [{"metric": "robots.r0.time_outside_arena_s", "op": ">", "value": 1.1},
                   {"metric": "robots.r0.time_outside_arena_s", "op": "<", "value": 1.4},
                   {"metric": "robots.r0.max_outside_arena_m", "op": ">", "value": 0.35},
                   {"metric": "robots.r0.max_outside_arena_m", "op": "<", "value": 0.45},
                   {"metric": "robots.r1.time_outside_arena_s", "op": "==", "value": 0.0}]})
    assert result.passed, result.report()
    assert any("robot r0: outside the arena for" in w for w in result.metrics["warnings"])
