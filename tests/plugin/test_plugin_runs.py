"""A user's plug-ins in whole runs (real simulator, real recorder; over UDP and in-process):
their values reach the recording, metrics.json and expect:, and when their code fails the robot
is stopped, the run finishes, says what raised where, and exits 3."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from testbed.recording.readback import entity_rows, scalar_series

LAB = Path(__file__).parent / "lab"
TRANSPORTS = ["udp", "inprocess"]


def _run(tmp_path, robots, transport="inprocess", duration=4.0, expect=(), runtime=None):
    doc = {"name": "plugin_run", "seed": 3, "duration_s": duration, "python_path": [str(LAB)], "robots": robots,
           "runtime": {"transport": transport, **(runtime or {})}, "expect": list(expect)}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "testbed", "run", str(path), "--out", str(out), "--no-progress"],
                       capture_output=True, text=True, timeout=600)
    metrics = json.loads((out / "metrics.json").read_text()) if (out / "metrics.json").exists() else None
    return p, metrics, out


def _robot(i, agent, x=1.0):
    return {"id": f"r{i}", "pose": [x, 1.0 + i, 0.0], "drive": "agent", "agent": {"settle_s": 0.5, **agent}}


@pytest.mark.parametrize("transport", TRANSPORTS)
def test_a_controller_that_raises_stops_its_robot_and_the_run_says_where(tmp_path, transport):
    robots = [_robot(0, {"controller": "lab_plugins:FailsAt", "params": {"at_s": 2.0}}),
              _robot(1, {"controller": "waypoint", "params": {"waypoints": [[3.5, 2.0]]}})]
    p, m, out = _run(tmp_path, robots, transport)
    assert p.returncode == 3, p.stderr
    fault = m["robots"]["r0"]["agent"]["fault"]
    assert fault.startswith("FailsAt.step raised ZeroDivisionError: float division by zero (")
    line = next(k for k, text in enumerate((LAB / "lab_plugins.py").read_text().splitlines(), 1) if "a / b" in text)
    assert fault.endswith(f"lab_plugins.py:{line})")
    assert any("controller failed, robot stopped" in w and "ZeroDivisionError" in w for w in m["warnings"])
    assert "ZeroDivisionError" in p.stderr  # the warnings block at the end of the run
    a = m["robots"]["r0"]["agent"]
    assert a["halted_at_end"] and a["halt_reason_at_end"] == "user_code"
    assert m["robots"]["r0"]["final_speed_mps"] < 0.01
    # it drove until the fault (0.15 m/s from 0.5 s), not after it
    assert 0.1 < m["robots"]["r0"]["distance_travelled_m"] < 0.15 * 2.0 + 0.05
    # the run went on for everyone: the other robot drove, every tick was answered
    assert m["sim_time_s"] == pytest.approx(4.0) and not m["interrupted"]
    assert m["robots"]["r1"]["distance_travelled_m"] > 0.3
    assert a["commands_received"] == m["robots"]["r1"]["agent"]["commands_received"] == 400
    assert entity_rows(out / "recording.rrd")


@pytest.mark.parametrize("how, text", [("nan", "ValueError: Command: v_mps and omega_radps must be finite, got nan"), ("type", "returned tuple (0.1, 0.0), not a testbed.plugin.Command")])
def test_a_nan_or_a_wrong_type_is_a_fault_too(tmp_path, how, text):
    p, m, _ = _run(tmp_path, [_robot(0, {"controller": "lab_plugins:FailsAt", "params": {"at_s": 1.0, "how": how}})],
                   duration=2.0)
    assert p.returncode == 3
    assert text in m["robots"]["r0"]["agent"]["fault"]
    assert m["robots"]["r0"]["final_speed_mps"] < 0.01


def test_an_estimator_that_raises_stops_its_robot(tmp_path):
    robots = [_robot(0, {"controller": "waypoint", "params": {"waypoints": [[3.5, 1.0]]},
                         "estimator": "lab_plugins:EstimatorFailsAt"})]
    p, m, _ = _run(tmp_path, robots, duration=5.0)
    assert p.returncode == 3
    fault = m["robots"]["r0"]["agent"]["fault"]
    assert fault.startswith("EstimatorFailsAt.correct raised FloatingPointError: covariance lost positive definiteness (")
    assert m["robots"]["r0"]["final_speed_mps"] < 0.01 and m["robots"]["r0"]["agent"]["halt_reason_at_end"] == "user_code"


@pytest.mark.parametrize("transport", TRANSPORTS)
def test_recorded_values_reach_the_recording_metrics_and_expectations(tmp_path, transport):
    expect = [{"metric": "series.robots.r0.phase", "op": "<", "value": 100},
              {"metric": "series.robots.r0.speed_seen_mps", "op": ">", "value": 0.05, "when": "eventually"},
              {"metric": "robots.r0.values.phase.max", "op": "==", "value": 99}]
    p, m, out = _run(tmp_path, [_robot(0, {"controller": "lab_plugins:Recorder"})], transport, duration=3.0,
                     expect=expect)
    assert p.returncode == 0, p.stderr
    assert m["expectations"]["failed"] == 0 and m["expectations"]["passed"] == 3
    v = m["robots"]["r0"]["values"]
    # recorded on every tick it moved: from the end of its 0.5 s calibration to the last tick
    assert v["phase"]["count"] == 250 and v["phase"]["min"] == 0
    # one tick's encoder speed moves in steps of 1 / (counts_per_m dt) = 0.16 m/s: its mean is the speed
    assert v["speed_seen_mps"]["mean"] == pytest.approx(0.1, abs=0.02)
    t, phase = scalar_series(out / "recording.rrd", "/plots/values/r0/phase")
    assert len(t) == 250 and np.array_equal(phase, (np.round(t * 100) % 100))
    rows = entity_rows(out / "recording.rrd")
    for shape in ("me", "ahead", "field"):
        assert rows.get(f"/world/values/r0/{shape}", 0) > 0, shape
    assert rows["/world/values/r0/field"] == 5  # every 50th tick from 50 to 250


def test_a_controller_slower_than_a_tick_is_waited_for_in_lockstep_and_reported(tmp_path):
    # Lockstep waits up to tick_timeout_s for each COMMAND: a step of 2.5 s against a 1 s timeout
    # misses its own tick and the next one or two (the agent is still in it when their SENSORs
    # come), counted and warned about; then the run goes on in step. child_nice 0 and a timeout
    # far above a tick, so that a busy machine adds no misses of its own.
    robots = [_robot(0, {"controller": "lab_plugins:Slow", "params": {"sleep_s": 2.5, "every": 120}})]
    p, m, _ = _run(tmp_path, robots, "udp", duration=3.0, runtime={"tick_timeout_s": 1.0, "child_nice": 0})
    assert p.returncode == 0, p.stderr
    slow = m["robots"]["r0"]["values"]["slow_steps"]["last"]
    misses = m["robots"]["r0"]["agent"]["deadline_misses"]
    assert slow >= 1 and 2 * slow <= misses <= 3 * slow + 2, (slow, misses)
    assert any("deadline misses" in w for w in m["warnings"])


def test_a_controller_slower_than_a_tick_misses_deadlines_in_realtime(tmp_path):
    # Realtime does not wait: a COMMAND that answers neither this tick nor the one before is a
    # deadline miss (the firmware keeps the last command until its watchdog).
    robots = [_robot(0, {"controller": "lab_plugins:Slow", "params": {"sleep_s": 0.08, "every": 40}})]
    p, m, _ = _run(tmp_path, robots, "udp", duration=3.0, runtime={"clock": "realtime"})
    assert p.returncode == 0, p.stderr
    assert m["robots"]["r0"]["agent"]["deadline_misses"] >= 3
    assert any("deadline misses" in w for w in m["warnings"])
