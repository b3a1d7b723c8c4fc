"""The full stack in lockstep: real processes, real UDP, deterministic, faults handled."""

import json
import os
import signal
import time

import numpy as np
import pytest

from runtime_helpers import SCENARIOS, SimClock, processes_mentioning, wait_for
from testbed.recording.readback import scalar_series
from testbed.runner import run_scenario
from testbed.scenario import load_scenario
from testbed.transport.endpoints import read_endpoints


def run(tmp_path, name, *overrides, sub="run"):
    scn = load_scenario(SCENARIOS / name, list(overrides))
    out = tmp_path / sub
    return run_scenario(scn, out, progress=False), out


def test_waypoint_robots_on_the_full_stack(tmp_path):
    m, out = run(tmp_path, "waypoints3.yaml", "duration_s=6")
    assert m["error"] is None and not m["interrupted"]
    roles = sorted({e.role.name.lower() for e in read_endpoints(out / "endpoints.json")})
    assert roles == ["agent", "mocap", "recorder", "sim"]
    for rid, r in m["robots"].items():
        a = r["agent"]
        # SENSOR(k) comes with the frames up to k - 1: 599 of the run's 600 frames are used.
        assert a["mocap_packets_received"] == a["mocap_packets_expected"] == 599, rid
        assert a["deadline_misses"] == 0 and a["commands_received"] == 600
        assert a["halts"] == 0 and a["yaw_rejections"] == 0
        assert a["mocap_gate_rejections"] == 0 and a["relocks"] == 0, "a real pose was taken for an outlier"
        # Kalman fusion of odometry, gyro and a millimetre-accurate camera.
        assert a["estimation_rms_position_m"] < 0.01 and a["estimation_rms_yaw_rad"] < 0.02
        # After the 2 s calibration the waypoint controller drives the robot.
        assert r["distance_travelled_m"] > 0.5, rid
    # Nothing the run's own processes sent was malformed. (Foreign datagrams, from whatever else
    # runs on the machine, are counted separately and are not the run's business.)
    for ep in ("sim", "recorder"):
        c = m["datagram_counters"][ep]
        assert c["received"] - c["accepted"] - c["foreign"] == 0, c
    assert processes_mentioning(str(out)) == [], "a process outlived the run"
    # Lockstep: every child yields to the simulator (runtime.child_nice, 19 by default) once set up.
    expected = min(19, os.nice(0) + 19)
    for log in ("mocap_node.log", "agent_node-0.log", "agent_node-1.log", "agent_node-2.log"):
        assert f"priority: nice {expected}" in (out / log).read_text(), log
    from rerun.chunk import RrdReader
    ents = {c.entity_path for c in RrdReader(str(out / "recording.rrd")).stream()}
    for e in ("/world/estimates/r0", "/world/estimates/r0/ellipse", "/world/mocap/r1", "/plots/command/r2/v",
              "/plots/est_error/r0", "/world/robots/r2"):
        assert e in ents


def test_lockstep_is_reproducible_from_the_seed(tmp_path):
    # With mocap latency: the frames an agent uses then are not the ones it sees first.
    a, _ = run(tmp_path, "waypoints3.yaml", "duration_s=4", "mocap.latency_frames=2", sub="a")
    b, _ = run(tmp_path, "waypoints3.yaml", "duration_s=4", "mocap.latency_frames=2", sub="b")
    c, _ = run(tmp_path, "waypoints3.yaml", "duration_s=4", "mocap.latency_frames=2", "seed=8", sub="c")
    assert a["final_poses"] == b["final_poses"]
    for rid in a["robots"]:
        assert a["robots"][rid]["agent"]["estimation_rms_position_m"] == b["robots"][rid]["agent"]["estimation_rms_position_m"]
    assert a["final_poses"] != c["final_poses"]


def test_a_signed_run_bound_to_every_interface_is_bit_identical_to_a_plain_loopback_run(tmp_path):
    plain, _ = run(tmp_path, "waypoints3.yaml", "duration_s=3", sub="plain")
    signed, out = run(tmp_path, "waypoints3.yaml", "duration_s=3", "runtime.host=0.0.0.0",
                      "runtime.signing.enabled=true", *(f"robots.r{i}.agent.host=0.0.0.0" for i in range(3)), sub="signed")
    assert signed["error"] is None
    assert signed["final_poses"] == plain["final_poses"]
    for rid, r in plain["robots"].items():
        assert signed["robots"][rid]["distance_travelled_m"] == r["distance_travelled_m"]
        assert signed["robots"][rid]["agent"]["estimation_rms_position_m"] == r["agent"]["estimation_rms_position_m"]
    # Every process signed and checked every datagram, and none of the run's own was refused.
    for who, c in signed["datagram_counters"].items():
        refused = {k: c[k] for k in ("unsigned", "signature", "replay", "role", "value", "length")}
        assert not any(refused.values()), (who, refused)
        assert c["accepted"] > 0, who
    info = json.loads((out / "endpoints.json").read_text())
    assert info["signing"] == {"required": True, "key_file": "signing.key", "window_s": 60.0}
    # An outside agent maps mocap poses to the arena from the same file: the thesis arena's centre.
    assert info["mocap_to_arena"] == {"offset_m": [2.5, 2.5], "rotation_rad": 0.0, "flip_y": False}
    assert 0 <= info["run_id"] < 2**32
    assert (out / "signing.key").stat().st_mode & 0o077 == 0, "the key file is readable by others"
    assert len(bytes.fromhex((out / "signing.key").read_text())) == 32
    assert any("0.0.0.0: the run's ports are reachable from other machines (signed)" in w for w in signed["warnings"])


def test_mocap_link_fault_halts_that_robot_only(testbed_run):
    # The scenario's own expectations: r1 halted within 0.5 s of its last frame, the others go on.
    result = testbed_run(SCENARIOS / "mocap_link_fault.yaml", duration_s=10)
    assert result.passed and result.metrics["expectations"]["skipped"] == 0, result.report()
    m = result.metrics
    r1 = m["robots"]["r1"]["agent"]
    assert r1["halts"] == 1 and r1["halt_reason_at_end"] == "mocap_stale"
    assert r1["mocap_packets_received"] == 800  # 8 s at 100 Hz, then nothing
    assert m["robots"]["r1"]["final_speed_mps"] < 0.01
    for rid in ("r0", "r2"):
        assert m["robots"][rid]["agent"]["halts"] == 0
        assert m["robots"][rid]["agent"]["mocap_packets_received"] == 999


def test_mocap_stall_halts_every_robot_within_500ms(tmp_path):
    m, out = run(tmp_path, "waypoints3.yaml", "duration_s=6", "mocap.stalls=[{start_s: 4.0, end_s: 100}]")
    for rid, r in m["robots"].items():
        a = r["agent"]
        assert a["halts"] == 1 and a["halt_reason_at_end"] == "mocap_stale", rid
        assert a["mocap_packets_received"] == 400
        assert r["final_speed_mps"] < 0.01, rid
    # When did they stop? Each agent's command drops to zero within 500 ms of its last packet
    # (the last frame, captured at 3.99 s, arrives with the 4.00 s SENSOR) and stays there;
    # before the stall it was driving.
    for rid in m["robots"]:
        t, v = scalar_series(out / "recording.rrd", f"/plots/command/{rid}/v")
        assert np.any(np.abs(v[(t > 2.5) & (t < 3.99)]) > 0.05), rid
        assert np.all(v[t >= 4.0 + 0.5 + 0.011] == 0.0), rid


def test_killed_agent_stops_its_robot_and_the_run_goes_on(tmp_path, launch):
    # Killing an agent breaks the scenario's own claims (no deadline miss, every robot drives):
    # its expectations would fail the run (exit 5); this test is about the fault handling.
    proc, out = launch(SCENARIOS / "waypoints3.yaml", "--duration", "7", "--set", "expect=[]", progress=True)
    clock = SimClock(proc)
    agent = wait_for(lambda: [p for p in processes_mentioning(str(out)) if b"agent_node" in open(f"/proc/{p}/cmdline", "rb").read()
                              and open(f"/proc/{p}/cmdline", "rb").read().split(b"\0")[-3:-2] == [b"0"]], 60, "agent 0")
    clock.wait_past(3.2)  # past the 2 s calibration: r0 is driving (the bar shows 0.1 s, rounded)
    os.kill(agent[0], signal.SIGKILL)
    assert proc.wait(timeout=120) == 0, clock.stderr_text()[-2000:]
    assert "agent r0 exited with code -9" in clock.stderr_text(), "the warnings block names the dead agent"
    m = json.loads((out / "metrics.json").read_text())
    r0 = m["robots"]["r0"]
    events = r0["agent"]["process_events"]
    assert events and "exited with code -9" in events[0]["event"]
    t_kill = events[0]["t_s"]
    assert 3.0 <= t_kill < 6.0
    # Its robot: no more commands, the firmware watchdog stopped it.
    assert r0["watchdog_trips"] == 1 and r0["final_speed_mps"] < 0.01
    # The tick it died in may miss; after that it is a dead process, not a miss per tick.
    assert r0["agent"]["deadline_misses"] <= 2
    for rid in ("r1", "r2"):  # the others carried on
        assert m["robots"][rid]["agent"]["deadline_misses"] == 0
        assert m["robots"][rid]["watchdog_trips"] == 0
    assert any("agent r0 exited with code -9" in w for w in m["warnings"])
    assert processes_mentioning(str(out)) == []


def test_ctrl_c_ends_every_process_and_leaves_outputs(tmp_path, launch):
    proc, out = launch(SCENARIOS / "waypoints3.yaml", "--duration", "600", "--set", "outputs.flush_every_s=1", progress=True)
    clock = SimClock(proc)
    wait_for(lambda: len(processes_mentioning(str(out))) >= 5, 60, "all processes")  # launcher, mocap, 3 agents
    clock.wait_past(1.5)  # past the first flush of the recording
    # A terminal's Ctrl-C reaches the whole process group; here it reaches the launcher only,
    # the harder case: the children must be shut down by it.
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130, clock.stderr_text()[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["interrupted"] and 0 < m["sim_time_s"] < 600
    from rerun.chunk import RrdReader
    assert any(c.entity_path == "/world/estimates/r1" for c in RrdReader(str(out / "recording.rrd")).stream())
    wait_for(lambda: processes_mentioning(str(out)) == [], 30, "children to exit")


def test_launcher_killed_outright_leaves_no_orphans(tmp_path, launch):
    proc, out = launch(SCENARIOS / "waypoints3.yaml", "--duration", "600")
    wait_for(lambda: len(processes_mentioning(str(out))) >= 5, 60, "all processes")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    # The children learn from the kernel (parent-death signal) and exit.
    wait_for(lambda: processes_mentioning(str(out)) == [] or None, 60, "orphans to exit")


def test_a_child_asks_to_die_with_its_parent_before_any_heavy_import():
    """The launcher can be killed while its children are still importing (a second or more on
    a busy machine): the parent-death signal must be set before those imports, so the entry
    module imports only the standard library, and a child whose parent is already gone exits."""
    import subprocess
    import sys
    probe = ("import sys, testbed.runtime.process; "
             "heavy = sorted(m for m in ('numpy', 'scipy', 'cv2', 'rerun', 'pybullet', 'pydantic', 'yaml') if m in sys.modules); "
             "print(heavy)")
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]"
    # A parent pid that is not our parent: the child exits at once, before importing its node.
    res = subprocess.run([sys.executable, "-m", "testbed.runtime.process", "agent_node", "/nonexistent", "0", "1"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 143 and "Traceback" not in res.stderr
