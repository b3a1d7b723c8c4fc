"""The agent process of one robot, started as
`python -m testbed.runtime.process agent_node RUN_DIR ROBOT_INDEX PARENT_PID` (see process.py).

It listens on its endpoint (endpoints.json), says HELLO to the simulator, and then answers every
SENSOR with a COMMAND, shares its estimate with its peers (STATE) and reports to the recorder
(TELEMETRY). It only ever acts on validated datagrams from the run's own addresses.
"""

from __future__ import annotations

import gc
import time
from pathlib import Path

import numpy as np

from ..control.registry import create
from ..mocap.packet import MocapPacket
from ..protocol.codec import (BeaconsMsg, CommandMsg, GoalMsg, HaltReason, HelloMsg, MeasurementMsg, Role, SensorMsg, ShutdownMsg,
                              StartMsg, StateMsg)
from ..protocol.acceptance import Peer
from ..transport.endpoints import read_run_info
from ..transport.udp import Endpoint
from .agent_core import AgentCore, SlamAgentCore
from .counters import reporting_counters
from .config import controller_params, fusion_config, handshake_wait_s, mocap_transform, seeds, share_targets
from .run_signing import child_signing
from ..scenario import load_scenario



def main(argv: list[str]) -> int:
    run_dir, index = argv
    index = int(index)
    run_dir = Path(run_dir)
    scn = load_scenario(run_dir / "scenario.resolved.yaml")
    robot = scn.robots[index]
    info = read_run_info(run_dir / "endpoints.json")
    eps = info.endpoints
    # Before START the simulator may be waiting for external agents: silence is expected that long.
    silent_s = scn.runtime.sim_silent_s
    handshake_s = handshake_wait_s(scn)
    me = next(e for e in eps if e.role == Role.AGENT and e.robot_id == index)
    sim = next(e for e in eps if e.role == Role.SIM).address
    recorder = next(e for e in eps if e.role == Role.RECORDER).address
    agents = {e.robot_id: e.address for e in eps if e.role == Role.AGENT}
    peers = [agents[j] for j in share_targets(scn, index) if j in agents]
    n = len(scn.robots)
    rng = np.random.default_rng(seeds(scn)[f"agent{index}"])
    fc = None
    if scn.tracking.enabled:
        if index == scn.fusion_index:
            from .tracking_link import fusion_centre
            fc = fusion_centre(scn, np.random.default_rng(seeds(scn)["tracking"].spawn(1)[0]))
    controller = create(robot.agent.controller, controller_params(scn, index), rng)
    lockstep = scn.runtime.clock == "lockstep"
    if robot.agent.controller == "slam":
        from . import slam_link
        core = SlamAgentCore(index, fusion_config(scn, robot), controller, mocap_transform(scn), slam_link.onboard(scn, index),
                             slam_link.schedule(scn), lockstep=lockstep)
    else:
        core = AgentCore(index, fusion_config(scn, robot), controller, mocap_transform(scn), lockstep=lockstep,
                         fusion_centre=fc, mocap_latency_frames=scn.mocap.latency_frames)
    hz = scn.physics.control_hz
    share_every = max(1, round(hz / robot.agent.share_hz))
    telemetry_every = max(1, round(hz / scn.outputs.record_hz))
    map_every = scn.heatmap_every_ticks
    last_tick = int(round(scn.duration_s * hz)) - 1  # its counters are the run's final figures
    # The endpoint takes from each run process only what it may send here (protocol.acceptance),
    # signed when the run signs: everything below acts on its sender's word.
    endpoint = Endpoint(me.host, me.port, accept_mocap=True, n_robots=n, n_trackables=n, me=Peer(Role.AGENT, index),
                        peers=info.peers(), fusion_index=scn.fusion_index if scn.tracking.enabled else None,
                        signing=child_signing(info))
    with reporting_counters(endpoint, run_dir, f"agent-{robot.id}") as ep:
        gc.freeze()  # start-up objects live for the whole run: keep the cyclic GC off them
        started = False
        last_sensor_tick = 0
        cpu_at_start = time.process_time()
        last_heard = time.monotonic()
        next_hello = 0.0
        while True:
            now = time.monotonic()
            if not started and now >= next_hello:
                ep.send(HelloMsg(Role.AGENT, index, ep.port), sim)
                next_hello = now + 0.2
            if now - last_heard > (silent_s if started else handshake_s):
                return 3
            for d in ep.poll(0.2):
                msg = d.message
                if d.sender.role == Role.SIM:
                    last_heard = time.monotonic()
                if isinstance(msg, StartMsg):
                    if msg.run_id != info.run_id:  # a START of another run, replayed
                        ep.discard("replay")
                        continue
                    if not started:
                        cpu_at_start = time.process_time()
                    started = True
                elif isinstance(msg, ShutdownMsg):
                    # Stop the robot: a halted COMMAND (reason shutdown) for the newest tick seen.
                    ep.send(CommandMsg(index, last_sensor_tick, 0.0, 0.0, halt_reason=HaltReason.SHUTDOWN), sim)
                    cpu = time.process_time()
                    print(f"agent {index}: {core.est.mocap_received} mocap packets, {core.goals_applied} goals, cpu {cpu:.2f} s "
                          f"({cpu - cpu_at_start:.2f} s after START)", flush=True)
                    return 0
                elif isinstance(msg, SensorMsg):
                    started = True
                    last_sensor_tick = msg.tick
                    share = msg.tick % share_every == 0 and bool(peers)
                    report = msg.tick % telemetry_every == 0 or msg.tick == last_tick
                    command, state, telemetry = core.on_sensor(msg, state=share, telemetry=report)
                    # GOALs first: queued at the sensors before the simulator can start the next tick.
                    for out in core.outbox:
                        if isinstance(out, GoalMsg) and out.robot_index != index and out.robot_index in agents:
                            ep.send(out, agents[out.robot_index])
                        ep.send(out, recorder)
                    ep.send(command, sim)
                    # Each datagram wakes its receiver: share and report at their own rates.
                    if share:
                        for p in peers:
                            ep.send(state, p)
                    if report:
                        ep.send(telemetry, recorder)
                    if msg.tick % map_every == 0 or msg.tick == last_tick:
                        cmap = core.coverage_map_msg(msg.tick, msg.time_s)
                        if cmap is not None:
                            ep.send(cmap, recorder)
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

