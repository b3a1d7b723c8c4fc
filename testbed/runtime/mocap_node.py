"""The mocap process, started as `python -m testbed.runtime.process mocap_node RUN_DIR PARENT_PID`
(see process.py).

It receives TRUTH from the simulator, measures the robots with the overhead-camera model
(noise, quantisation, field of view, faults) and publishes one thesis-format packet per robot
per frame to that robot's agent (and every packet to each extra destination). With
mocap.natnet enabled it also serves the same frames as NatNet (testbed.natnet.server), a
participant of this loop: its requests are answered whenever the loop wakes, and every
published frame goes to its clients.
lockstep: one frame per TRUTH, then TICK_DONE to the simulator.
realtime: frames on its own wall-clock deadline loop at the control rate, from the latest TRUTH.
"""

from __future__ import annotations

import gc
import json
import time
from pathlib import Path

import numpy as np

from ..protocol.codec import Role, ShutdownMsg, StartMsg, TickDoneMsg, TruthMsg, HelloMsg, NO_ROBOT
from ..protocol.acceptance import Peer
from ..transport.endpoints import read_run_info
from ..transport.udp import Endpoint
from .clock import DeadlineClock
from .counters import reporting_counters
from .config import handshake_wait_s, mocap_system, natnet_server, seeds
from .run_signing import child_signing
from ..scenario import load_scenario



def main(argv: list[str]) -> int:
    (run_dir,) = argv
    run_dir = Path(run_dir)
    scn = load_scenario(run_dir / "scenario.resolved.yaml")
    info = read_run_info(run_dir / "endpoints.json")
    eps = info.endpoints
    # Before START the simulator may be waiting for external agents: silence is expected that long.
    silent_s = scn.runtime.sim_silent_s
    handshake_s = handshake_wait_s(scn)
    me = next(e for e in eps if e.role == Role.MOCAP)
    sim = next(e for e in eps if e.role == Role.SIM).address
    agents = {e.robot_id: e.address for e in eps if e.role == Role.AGENT}
    extras = [(h, int(p)) for h, _, p in (d.rpartition(":") for d in scn.mocap.extra_destinations)]
    system = mocap_system(scn, np.random.default_rng(seeds(scn)["mocap"]))
    realtime = scn.runtime.clock == "realtime"
    endpoint = Endpoint(me.host, me.port, n_robots=len(scn.robots), me=Peer(Role.MOCAP), peers=info.peers(),
                        signing=child_signing(info))
    natnet = natnet_server(scn, system, info.natnet) if info.natnet else None
    try:
        return _loop(run_dir, scn, info, system, endpoint, natnet, sim, agents, extras, silent_s, handshake_s, realtime)
    finally:
        if natnet is not None:
            natnet.close()
            (run_dir / "natnet.counters.json").write_text(json.dumps(natnet.counters))


def _loop(run_dir, scn, info, system, endpoint, natnet, sim, agents, extras, silent_s, handshake_s, realtime) -> int:
    with reporting_counters(endpoint, run_dir, "mocap") as ep:

        def publish(truth: np.ndarray) -> None:
            pub = system.step(truth)
            if pub is None:
                return
            for rid, data in pub.datagrams.items():
                if rid in agents:
                    ep.send(data, agents[rid])
                for x in extras:
                    # Outside the run: the thesis format as it is (such a listener cannot verify).
                    ep.send(data, x, sign=False)
            if natnet is not None:
                f = pub.frame
                natnet.publish(natnet.stream.frame(f.frame, f.capture_t_s, pub.publish_t_s, f.poses))

        gc.freeze()  # start-up objects live for the whole run: keep the cyclic GC off them
        started, latest, last_heard, next_hello = False, None, time.monotonic(), 0.0
        clock = None
        while True:
            now = time.monotonic()
            if not started and now >= next_hello:
                ep.send(HelloMsg(Role.MOCAP, NO_ROBOT, ep.port), sim)
                next_hello = now + 0.2
            if now - last_heard > (silent_s if started else handshake_s):
                return 3
            wait = 0.2 if clock is None else max(0.0, clock.t0 + (clock.k + 1) * clock.period - now)
            batch = ep.poll(wait)
            if natnet is not None:
                natnet.service()
            for d in batch:
                msg = d.message
                last_heard = time.monotonic()
                if isinstance(msg, StartMsg):
                    if msg.run_id != info.run_id:  # a START of another run, replayed
                        ep.discard("replay")
                        continue
                    started = True
                    if realtime and clock is None:
                        clock = DeadlineClock(1.0 / scn.physics.control_hz)
                elif isinstance(msg, ShutdownMsg):
                    served = "" if natnet is None else f", NatNet to {len(natnet.clients)} client(s)"
                    print(f"mocap: {system.next_frame} frames{served}, cpu {time.process_time():.2f} s", flush=True)
                    return 0
                elif isinstance(msg, TruthMsg):
                    started = True
                    latest = msg.as_array()
                    if not realtime:
                        publish(latest)
                        ep.send(TickDoneMsg(Role.MOCAP, NO_ROBOT, msg.tick), sim)
            if clock is not None and time.monotonic() >= clock.t0 + (clock.k + 1) * clock.period:
                clock.wait_next()
                if latest is not None:
                    publish(latest)

