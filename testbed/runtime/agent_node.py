"""The agent process of one robot, started as
`python -m testbed.runtime.process agent_node RUN_DIR ROBOT_INDEX PARENT_PID` (see process.py).

It listens on its endpoint (endpoints.json), says HELLO to the simulator until START, and hands
every datagram to its ``AgentService`` (what it does with them: agent_service.py). It only ever
acts on validated datagrams from the run's own addresses, signed when the run signs, and stops
its robot and exits when the simulator falls silent.
"""

from __future__ import annotations

import gc
import time
from pathlib import Path

from ..protocol.codec import Role
from ..scenario import load_scenario
from ..transport.endpoints import read_run_info
from ..transport.udp import Endpoint
from .agent_service import AgentService, agent_endpoint
from .config import handshake_wait_s, yield_to_simulator
from .counters import reporting_counters
from .ports import inherited_socket
from .run_signing import child_signing


def main(argv: list[str]) -> int:
    run_dir, index = argv
    index = int(index)
    run_dir = Path(run_dir)
    scn = load_scenario(run_dir / "scenario.resolved.yaml")
    info = read_run_info(run_dir / "endpoints.json")
    # Before START the simulator may be waiting for external agents: silence is expected that long.
    silent_s = scn.runtime.sim_silent_s
    handshake_s = handshake_wait_s(scn)
    host, port, rules = agent_endpoint(scn, info, index)
    endpoint = Endpoint(host, port, signing=child_signing(info), sock=inherited_socket(), **rules)
    with reporting_counters(endpoint, run_dir, f"agent-{scn.robots[index].id}") as ep:
        agent = AgentService(scn, index, info, ep)
        gc.freeze()  # start-up objects live for the whole run: keep the cyclic GC off them
        print(f"priority: nice {yield_to_simulator(scn)}", flush=True)
        last_heard = time.monotonic()
        next_hello = 0.0
        while True:
            now = time.monotonic()
            if not agent.started and now >= next_hello:
                ep.send(agent.hello(), agent.sim)
                next_hello = now + 0.2
            if now - last_heard > (silent_s if agent.started else handshake_s):
                return 3
            for d in ep.poll(0.2):
                if d.sender.role == Role.SIM:
                    last_heard = time.monotonic()
                rc = agent.handle(d)
                if rc is not None:
                    print(agent.summary, flush=True)
                    return rc
