"""The mocap process, started as `python -m testbed.runtime.process mocap_node RUN_DIR PARENT_PID`
(see process.py).

It says HELLO to the simulator until START and hands every datagram to its ``MocapService``
(what it does with them: mocap_service.py). With mocap.natnet enabled it also serves the same
frames as NatNet (testbed.natnet.server), a participant of this loop: its requests are answered
whenever the loop wakes. realtime: frames on its own wall-clock deadline loop at the control
rate, from the latest TRUTH.
"""

from __future__ import annotations

import gc
import json
import time
from pathlib import Path

from ..scenario import load_scenario
from ..transport.endpoints import read_run_info
from ..transport.udp import Endpoint
from .clock import DeadlineClock
from .config import handshake_wait_s, yield_to_simulator, natnet_server
from .counters import reporting_counters, write_schedule
from .mocap_service import MocapService, mocap_endpoint
from .ports import inherited_natnet_sockets, inherited_socket
from .run_signing import child_signing


def main(argv: list[str]) -> int:
    (run_dir,) = argv
    run_dir = Path(run_dir)
    scn = load_scenario(run_dir / "scenario.resolved.yaml")
    info = read_run_info(run_dir / "endpoints.json")
    host, port, rules = mocap_endpoint(scn, info)
    endpoint = Endpoint(host, port, signing=child_signing(info), sock=inherited_socket(), **rules)
    natnet = None
    with reporting_counters(endpoint, run_dir, "mocap") as ep:
        mocap = MocapService(scn, info, ep)
        try:
            if info.natnet:
                natnet = mocap.natnet = natnet_server(scn, mocap.system, info.natnet, inherited_natnet_sockets())
            return _loop(scn, mocap, ep, natnet)
        finally:
            if mocap.clock is not None:  # realtime: however the loop ended
                write_schedule(run_dir, mocap.clock.report())
            if natnet is not None:
                natnet.close()
                (run_dir / "natnet.counters.json").write_text(json.dumps(natnet.counters))


def _loop(scn, mocap: MocapService, ep, natnet) -> int:
    # Before START the simulator may be waiting for external agents: silence is expected that long.
    silent_s, handshake_s = scn.runtime.sim_silent_s, handshake_wait_s(scn)
    gc.freeze()  # start-up objects live for the whole run: keep the cyclic GC off them
    print(f"priority: nice {yield_to_simulator(scn)}", flush=True)
    last_heard, next_hello = time.monotonic(), 0.0
    while True:
        clock = mocap.clock
        now = time.monotonic()
        if not mocap.started and now >= next_hello:
            ep.send(mocap.hello(), mocap.sim)
            next_hello = now + 0.2
        if now - last_heard > (silent_s if mocap.started else handshake_s):
            return 3
        wait = 0.2 if clock is None else max(0.0, clock.t0 + (clock.k + 1) * clock.period - now)
        batch = ep.poll(wait)
        if natnet is not None:
            natnet.service()
        for d in batch:
            last_heard = time.monotonic()
            rc = mocap.handle(d)
            if rc is not None:
                print(mocap.summary, flush=True)
                return rc
            if mocap.realtime and mocap.started and mocap.clock is None:
                clock = mocap.clock = DeadlineClock(1.0 / scn.physics.control_hz)
        if clock is not None and time.monotonic() >= clock.t0 + (clock.k + 1) * clock.period:
            clock.wait_next()
            if mocap.latest is not None:
                mocap.publish(mocap.latest)
