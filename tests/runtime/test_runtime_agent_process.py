"""The agent process as a simulator written from docs/protocol.md sees it: this test plays the
simulator (and the recorder) on its own sockets, and checks the agent's side of section 6.1."""

import os
import subprocess
import sys
import time

from testbed.protocol.codec import (ClockMode, CommandMsg, HaltReason, HelloMsg, Role, SensorMsg, ShutdownMsg,
                                    ShutdownReason, StartMsg)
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
