"""What an agent does with each datagram it accepted, whatever carries them: the agent process
(``agent_node``, over UDP) and an in-process run (``testbed.transport.inprocess``) both drive
this one object, so the two cannot answer differently.

Per SENSOR it answers with a COMMAND, shares its estimate with its peers (STATE) and reports to
the recorder (TELEMETRY), each at its own rate; STATE, MEASUREMENT, GOAL, BEACONS and mocap
packets go to the socket-free ``AgentCore``.
"""

from __future__ import annotations

import secrets
import sys
import time

import numpy as np

from ..mocap.packet import MocapPacket
from ..plugin.loading import construct
from ..plugin.wire import values_messages
from ..protocol.acceptance import Peer
from ..protocol.codec import (BeaconsMsg, CommandMsg, FaultMsg, GoalMsg, HaltReason, HelloMsg, MeasurementMsg, Role,
                              SensorMsg, ShutdownMsg, StartMsg, StateMsg)
from ..scenario.plugins import setup_for
from ..scenario.seeds import agent_rng
from .agent_core import AgentCore, SlamAgentCore
from .config import controller_params, mocap_transform, seeds, share_targets


def agent_endpoint(scn, info, index: int) -> tuple[str, int, dict]:
    """(host, port, receiver rules) of robot ``index``'s agent endpoint: it takes from each run
    process only what that process may send here (protocol.acceptance)."""
    me = next(e for e in info.endpoints if e.role == Role.AGENT and e.robot_id == index)
    n = len(scn.robots)
    return me.host, me.port, dict(accept_mocap=True, n_robots=n, n_trackables=n, me=Peer(Role.AGENT, index),
                                  peers=info.peers(), fusion_index=scn.fusion_index if scn.tracking.enabled else None)


class AgentService:
    """Robot ``index``'s agent on endpoint ``ep`` (anything with ``send``, ``discard``, ``port``)."""

    def __init__(self, scn, index: int, info, ep):
        self.scn, self.index, self.info, self.ep = scn, index, info, ep
        robot = scn.robots[index]
        eps = info.endpoints
        self.sim = next(e for e in eps if e.role == Role.SIM).address
        self.recorder = next(e for e in eps if e.role == Role.RECORDER).address
        self.agents = {e.robot_id: e.address for e in eps if e.role == Role.AGENT}
        self.peers = [self.agents[j] for j in share_targets(scn, index) if j in self.agents]
        rng = agent_rng(scn, index)
        fc = None
        if scn.tracking.enabled and index == scn.fusion_index:
            from .tracking_link import fusion_centre
            fc = fusion_centre(scn, np.random.default_rng(seeds(scn)["tracking"].spawn(1)[0]))
        # The plug-ins, as validation built them: a user's module is found on python_path here
        # too (an agent process imports it anew).
        sys.path[:0] = [d for d in scn.python_path if d not in sys.path]
        agent = robot.agent
        setup = setup_for(scn, index, rng)
        controller = construct(agent.controller_class, controller_params(scn, index), setup)
        lockstep = scn.runtime.clock == "lockstep"
        counts_per_m = robot.model.encoder.counts_per_m
        if agent.kind == "slam":
            from . import slam_link
            self.core = SlamAgentCore(index, controller, mocap_transform(scn), slam_link.onboard(scn, index),
                                      slam_link.schedule(scn), lockstep=lockstep, counts_per_m=counts_per_m)
        else:
            estimator = construct(agent.estimator_class, agent.estimator_params_value, setup)
            self.core = AgentCore(index, estimator, controller, mocap_transform(scn), lockstep=lockstep,
                                  fusion_centre=fc, mocap_latency_frames=scn.mocap.latency_frames,
                                  counts_per_m=counts_per_m)
        self.fault_sent = False
        hz = scn.physics.control_hz
        self.share_every = max(1, round(hz / robot.agent.share_hz))
        self.telemetry_every = max(1, round(hz / scn.outputs.record_hz))
        self.map_every = scn.heatmap_every_ticks
        self.last_tick = int(round(scn.duration_s * hz)) - 1  # its counters are the run's final figures
        self.started = False
        self.last_sensor_tick = 0
        self.cpu_at_start = time.process_time()
        self.session = secrets.randbits(32)  # its HELLOs' session: a restart is a new one (docs/protocol.md 5.2)
        self.summary = ""  # what the agent says when it ends (its process prints it to its log)

    def hello(self) -> HelloMsg:
        return HelloMsg(Role.AGENT, self.index, self.ep.port, self.session)

    def handle(self, d) -> int | None:
        """Act on one accepted datagram; the exit code when it ends the agent (SHUTDOWN), else None."""
        msg, ep, core, index = d.message, self.ep, self.core, self.index
        if isinstance(msg, StartMsg):
            if msg.run_id != self.info.run_id:  # a START of another run, replayed
                ep.discard("replay")
                return None
            if not self.started:
                self.cpu_at_start = time.process_time()
            self.started = True
        elif isinstance(msg, ShutdownMsg):
            # Stop the robot: a halted COMMAND (reason shutdown) for the newest tick seen.
            ep.send(CommandMsg(index, self.last_sensor_tick, 0.0, 0.0, halt_reason=HaltReason.SHUTDOWN), self.sim)
            cpu = time.process_time()
            self.summary = (f"agent {index}: {core.mocap_received} mocap packets, {core.goals_applied} goals, cpu {cpu:.2f} s "
                            f"({cpu - self.cpu_at_start:.2f} s after START)")
            return 0
        elif isinstance(msg, SensorMsg):
            self.started = True
            self.last_sensor_tick = msg.tick
            share = msg.tick % self.share_every == 0 and bool(self.peers)
            report = msg.tick % self.telemetry_every == 0 or msg.tick == self.last_tick
            command, state, telemetry = core.on_sensor(msg, state=share, telemetry=report)
            # COMMAND(k) last: it is the agent's "tick done" (docs/protocol.md 6.1), so that all it
            # sent for tick k (GOALs at the sensors, its reports at the recorder) is queued there
            # before the simulator goes on, however late this process is scheduled.
            if core.fault is not None and not self.fault_sent:
                f = core.fault
                ep.send(FaultMsg(index, f.tick, f.t_s, f.part, f.text), self.sim)
                self.fault_sent = True
            # Outputs refused at the controller's own call what VALUES cannot carry (test_outputs.py).
            for values in values_messages(index, msg.tick, msg.time_s, core.values):
                ep.send(values, self.recorder)
            for out in core.outbox:
                if isinstance(out, GoalMsg) and out.robot_index != index and out.robot_index in self.agents:
                    ep.send(out, self.agents[out.robot_index])
                ep.send(out, self.recorder)
            # Each datagram wakes its receiver: share and report at their own rates.
            if share:
                for p in self.peers:
                    ep.send(state, p)
            if report:
                ep.send(telemetry, self.recorder)
            if msg.tick % self.map_every == 0 or msg.tick == self.last_tick:
                cmap = core.coverage_map_msg(msg.tick, msg.time_s)
                if cmap is not None:
                    ep.send(cmap, self.recorder)
            ep.send(command, self.sim)
        elif isinstance(msg, StateMsg):
            core.on_state(msg)
        elif isinstance(msg, MeasurementMsg):
            core.on_measurement(msg)
        elif isinstance(msg, GoalMsg):
            core.on_goal(msg)
        elif isinstance(msg, BeaconsMsg) and isinstance(core, SlamAgentCore):
            core.on_beacons(msg)
        elif isinstance(msg, MocapPacket):
            core.on_mocap(msg)
        return None
