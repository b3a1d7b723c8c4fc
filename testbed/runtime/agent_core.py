"""One robot's agent logic without sockets: sensors and mocap in, command, state and telemetry out.

Per control tick the simulator's SENSOR message is the agent's clock. Mocap packets are applied
after the odometry prediction up to the SENSOR time, then the controller runs. In lockstep the
mocap works one tick ahead, so at SENSOR(k) the frames captured before tick k (numbers < k) have
certainly arrived and frame k may or may not have: only frames < k are used, the rest wait for
the next SENSOR, so the result never depends on which datagram the OS delivered first. Peer estimates are those shared up to the previous
tick, so the result does not depend on which peer's datagram the OS delivered first.
"""

from __future__ import annotations

import numpy as np

from ..control.base import Pose
from ..estimation.fusion import AgentEstimator, FusionConfig
from ..mocap.frames import MocapTransform
import math

from ..protocol.codec import (MAX_MAP_CELLS, CommandMsg, CoverageMapMsg, HaltReason, StateMsg, TelemetryMsg,
                              covariance_upper)


class AgentCore:
    def __init__(self, robot_index: int, fusion: FusionConfig, controller, transform: MocapTransform,
                 lockstep: bool = True):
        self.index = robot_index
        self.est = AgentEstimator(fusion)
        self.controller = controller
        self.transform = transform
        self.lockstep = lockstep
        self.pending_mocap: list = []
        self.peers: dict[int, Pose] = {}
        self.mocap_pose: np.ndarray | None = None     # last own pose accepted, arena frame
        self.halt_reason = HaltReason.NONE
        self.halts = 0
        self.halt_log: list[tuple[float, str]] = []
        self.deadline_misses = 0

    def on_mocap(self, packet) -> None:
        self.pending_mocap.append(packet)

    def on_state(self, msg: StateMsg) -> None:
        if msg.robot_index != self.index:
            self.peers[msg.robot_index] = msg.pose

    def on_sensor(self, msg) -> tuple[CommandMsg, StateMsg, TelemetryMsg]:
        """Advance to the SENSOR's time and decide this tick's command."""
        t = msg.time_s
        self.est.add_odometry(t, msg.left_counts, msg.right_counts, list(msg.gyro_radps) or 0.0)
        due = [p for p in self.pending_mocap if not self.lockstep or p.frame < msg.tick]
        self.pending_mocap = [p for p in self.pending_mocap if self.lockstep and p.frame >= msg.tick]
        for pkt in due:
            self._apply_mocap(t, pkt)

        if self.est.calibrating:
            reason = HaltReason.CALIBRATING
        elif self.est.should_halt(t):
            reason = HaltReason.MOCAP_STALE
        else:
            reason = HaltReason.NONE
        if reason != self.halt_reason and reason == HaltReason.MOCAP_STALE:
            self.halts += 1
            self.halt_log.append((t, "mocap stale"))
        self.halt_reason = reason
        x, y, yaw = (float(v) for v in self.est.state)
        if reason == HaltReason.NONE:
            cmd = self.controller.compute(t, Pose(x, y, yaw), dict(self.peers))
            v, w = float(cmd.v_mps), float(cmd.omega_radps)
        else:
            v, w = 0.0, 0.0
        cov = covariance_upper(self.est.covariance)
        command = CommandMsg(self.index, msg.tick, v, w, halt_reason=reason)
        state = StateMsg(self.index, t, x, y, yaw, cov, calibrating=self.est.calibrating, halted=reason != HaltReason.NONE)
        mz = self.mocap_pose if self.mocap_pose is not None else (np.nan, np.nan, np.nan)
        telemetry = TelemetryMsg(
            self.index, msg.tick, t, x, y, yaw, cov, float(mz[0]), float(mz[1]), float(mz[2]), v, w,
            mocap_received=self.est.mocap_received, yaw_rejections=self.est.yaw_rejections,
            deadline_misses=self.deadline_misses, halts=self.halts, halt_reason=reason,
            calibrating=self.est.calibrating,
        )
        return command, state, telemetry

    def coverage_map_msg(self, tick: int, t_s: float) -> CoverageMapMsg | None:
        """The controller's own coverage map as a COVERAGE_MAP, or None if it keeps none. A grid
        too large for one datagram is sent every s-th cell (the recording is a picture)."""
        cmap = self.controller.coverage_map()
        if cmap is None:
            return None
        levels = cmap.levels_u8()
        stride = math.ceil(math.sqrt(levels.size / MAX_MAP_CELLS))
        if stride > 1:
            levels = levels[::stride, ::stride]
            while levels.size > MAX_MAP_CELLS:  # ceil of the rows and columns can overshoot
                stride += 1
                levels = cmap.levels_u8()[::stride, ::stride]
        return CoverageMapMsg.from_levels(self.index, tick, t_s, cmap.c_star, levels)

    def _apply_mocap(self, t: float, pkt) -> None:
        # The thesis robots took the other robots' poses from the same mocap packet.
        usable = pkt.usable()
        others = [j for j in range(len(usable)) if usable[j] and j != self.index]
        if others:
            arena = self.transform.to_arena(pkt.poses[others])
            for j, row in zip(others, arena):
                self.peers[j] = Pose(float(row[0]), float(row[1]), float(row[2]))
        own = pkt.own_pose() if pkt.receiver_id == self.index else None
        if own is None:
            self.est.add_mocap(t, None)
            return
        arena = self.transform.to_arena(np.asarray(own, dtype=float))
        if self.est.add_mocap(t, arena):
            self.mocap_pose = arena
