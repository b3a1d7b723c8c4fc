"""The agent process as a simulator written from docs/protocol.md sees it: this test plays the
simulator (and the recorder) on its own sockets, and checks the agent's side of section 6.1."""

import json
import math
import os
import subprocess
import sys
import time

from testbed.protocol.codec import (ClockMode, CommandMsg, HaltReason, HelloMsg, Role, SensorMsg, ShutdownMsg,
                                    ShutdownReason, StartMsg, TelemetryMsg)
from testbed.scenario import dump_scenario, validate_scenario
from testbed.transport.endpoints import EndpointInfo, write_endpoints
from testbed.transport.udp import Endpoint


def _receive(ep, kind, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for d in ep.poll(0.2):
            if isinstance(d.message, kind):
                return d.message
    raise AssertionError(f"no {kind.__name__} within {timeout_s} s")


def test_an_agent_stops_its_robot_with_a_halted_command_on_shutdown(tmp_path):
    scn = validate_scenario({"name": "one", "robots": [{"id": "r0", "pose": [1, 1, 0], "drive": "agent",
                                                         "agent": {"settle_s": 0.1}}]})
    (tmp_path / "scenario.resolved.yaml").write_text(dump_scenario(scn))
    with Endpoint("127.0.0.1", 0) as sim, Endpoint("127.0.0.1", 0) as recorder, Endpoint("127.0.0.1", 0) as agent_port:
        agent_addr = agent_port.address
        agent_port.close()  # only to reserve a free port number for endpoints.json
        write_endpoints(tmp_path / "endpoints.json", [
            EndpointInfo(Role.SIM, None, *sim.address), EndpointInfo(Role.RECORDER, None, *recorder.address),
            EndpointInfo(Role.MOCAP, None, *recorder.address), EndpointInfo(Role.AGENT, 0, *agent_addr)])
        proc = subprocess.Popen([sys.executable, "-m", "testbed.runtime.process", "agent_node", str(tmp_path), "0",
                                 str(os.getpid())], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        try:
            hello = _receive(sim, HelloMsg)
            assert (hello.role, hello.robot_index) == (Role.AGENT, 0)
            sim.send(StartMsg(1, ClockMode.LOCKSTEP, 1, 0, 0.0, 100.0, 1000.0, 100.0, 1.0), agent_addr)
            for k in range(3):
                sim.send(SensorMsg(0, k, k / 100.0, 0, 0, (0.0,)), agent_addr)
                assert _receive(sim, CommandMsg, 20).tick == k, k
            sim.send(ShutdownMsg(ShutdownReason.END_OF_RUN, 2), agent_addr)
            last = _receive(sim, CommandMsg)
            assert last.halt_reason == HaltReason.SHUTDOWN and (last.v_mps, last.omega_radps) == (0.0, 0.0)
            assert last.tick == 2
            assert proc.wait(timeout=60) == 0
        finally:
            if proc.poll() is None:
                proc.kill()


def test_before_its_first_estimate_an_agent_halts_calibrating_and_telemetry_comes_at_the_recording_rate(tmp_path):
    """6.1: a halted COMMAND (reason 2) per SENSOR while calibrating, TELEMETRY with the flag set
    and no mocap pose; 4.6: TELEMETRY every round(control_hz / record_hz) ticks and on the last
    tick; section 2: a START of another run is dropped (replay) and the one of this run taken."""
    scn = validate_scenario({"name": "one", "duration_s": 0.12, "outputs": {"record_hz": 20},
                             "robots": [{"id": "r0", "pose": [1, 1, 0], "drive": "agent", "agent": {"settle_s": 1.0}}]})
    (tmp_path / "scenario.resolved.yaml").write_text(dump_scenario(scn))
    with Endpoint("127.0.0.1", 0) as sim, Endpoint("127.0.0.1", 0) as recorder, Endpoint("127.0.0.1", 0) as agent_port:
        agent_addr = agent_port.address
        agent_port.close()
        write_endpoints(tmp_path / "endpoints.json", [
            EndpointInfo(Role.SIM, None, *sim.address), EndpointInfo(Role.RECORDER, None, *recorder.address),
            EndpointInfo(Role.MOCAP, None, *recorder.address), EndpointInfo(Role.AGENT, 0, *agent_addr)], run_id=77)
        proc = subprocess.Popen([sys.executable, "-m", "testbed.runtime.process", "agent_node", str(tmp_path), "0",
                                 str(os.getpid())], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        try:
            _receive(sim, HelloMsg)
            sim.send(StartMsg(76, ClockMode.LOCKSTEP, 1, 0, 0.0, 100.0, 1000.0, 100.0, 1.0), agent_addr)  # another run's
            sim.send(StartMsg(77, ClockMode.LOCKSTEP, 1, 0, 0.0, 100.0, 1000.0, 100.0, 1.0), agent_addr)
            telemetry_ticks = []
            for k in range(12):
                sim.send(SensorMsg(0, k, k / 100.0, 0, 0, (0.0,)), agent_addr)
                cmd = _receive(sim, CommandMsg, 20)
                assert (cmd.tick, cmd.halt_reason, cmd.v_mps, cmd.omega_radps) == (k, HaltReason.CALIBRATING, 0.0, 0.0)
                # 6.1: COMMAND(k) is sent last, so the tick's TELEMETRY is queued here already.
                got = [d.message for d in recorder.recv_all() if isinstance(d.message, TelemetryMsg)]
                assert [m.tick for m in got] == ([k] if k in (0, 5, 10, 11) else []), k
                assert all(m.calibrating and math.isnan(m.mocap_x_m) for m in got)
                telemetry_ticks += [m.tick for m in got]
            sim.send(ShutdownMsg(ShutdownReason.END_OF_RUN, 11), agent_addr)
            _receive(sim, CommandMsg)
            assert proc.wait(timeout=60) == 0
            assert telemetry_ticks == [0, 5, 10, 11]
            counters = json.loads((tmp_path / "agent-r0.counters.json").read_text())
            assert counters["replay"] == 1
        finally:
            if proc.poll() is None:
                proc.kill()
