"""What the mocap does with each datagram it accepted, whatever carries them: the mocap process
(``mocap_node``, over UDP) and an in-process run (``testbed.transport.inprocess``) both drive
this one object.

TRUTH in, the overhead-camera model (``testbed.mocap.system``) measures the robots, and one
thesis-format packet per robot per frame goes to that robot's agent (and every packet to each
extra destination, and each frame to the NatNet clients when the run serves NatNet).
lockstep: one frame per TRUTH, then TICK_DONE to the simulator; realtime: the process publishes
the latest TRUTH on its own deadline loop (``publish``).
"""

from __future__ import annotations

import secrets
import time

import numpy as np

from ..protocol.codec import NO_ROBOT, HelloMsg, Role, ShutdownMsg, StartMsg, TickDoneMsg, TruthMsg
from ..protocol.acceptance import Peer
from .config import mocap_system, seeds


def mocap_endpoint(scn, info) -> tuple[str, int, dict]:
    """(host, port, receiver rules) of the mocap's endpoint."""
    me = next(e for e in info.endpoints if e.role == Role.MOCAP)
    return me.host, me.port, dict(n_robots=len(scn.robots), me=Peer(Role.MOCAP), peers=info.peers())


class MocapService:
    """The run's mocap on endpoint ``ep``; ``natnet`` a ``testbed.natnet.server`` or None."""

    def __init__(self, scn, info, ep, natnet=None):
        self.scn, self.info, self.ep, self.natnet = scn, info, ep, natnet
        eps = info.endpoints
        self.sim = next(e for e in eps if e.role == Role.SIM).address
        self.agents = {e.robot_id: e.address for e in eps if e.role == Role.AGENT}
        self.extras = [(h, int(p)) for h, _, p in (d.rpartition(":") for d in scn.mocap.extra_destinations)]
        self.system = mocap_system(scn, np.random.default_rng(seeds(scn)["mocap"]))
        self.realtime = scn.runtime.clock == "realtime"
        self.started = False
        self.latest: np.ndarray | None = None  # the newest TRUTH's poses
        self.clock = None  # realtime: the process's DeadlineClock, from START
        self.summary = ""
        self.session = secrets.randbits(32)  # its HELLOs' session (docs/protocol.md 5.2)

    def hello(self) -> HelloMsg:
        return HelloMsg(Role.MOCAP, NO_ROBOT, self.ep.port, self.session)

    def publish(self, truth: np.ndarray) -> None:
        pub = self.system.step(truth)
        if pub is None:
            return
        ep = self.ep
        for rid, data in pub.datagrams.items():
            if rid in self.agents:
                ep.send(data, self.agents[rid])
            for x in self.extras:
                # Outside the run: the thesis format as it is (such a listener cannot verify).
                ep.send(data, x, sign=False)
        if self.natnet is not None:
            f = pub.frame
            self.natnet.publish(self.natnet.stream.frame(f.frame, f.capture_t_s, pub.publish_t_s, f.poses))

    def handle(self, d) -> int | None:
        """Act on one accepted datagram; the exit code when it ends the mocap (SHUTDOWN), else None."""
        msg = d.message
        if isinstance(msg, StartMsg):
            if msg.run_id != self.info.run_id:  # a START of another run, replayed
                self.ep.discard("replay")
                return None
            self.started = True
        elif isinstance(msg, ShutdownMsg):
            served = "" if self.natnet is None else f", NatNet to {len(self.natnet.clients)} client(s)"
            self.summary = f"mocap: {self.system.next_frame} frames{served}, cpu {time.process_time():.2f} s"
            return 0
        elif isinstance(msg, TruthMsg):
            self.started = True
            self.latest = msg.as_array()
            if not self.realtime:
                self.publish(self.latest)
                self.ep.send(TickDoneMsg(Role.MOCAP, NO_ROBOT, msg.tick), self.sim)
        return None
