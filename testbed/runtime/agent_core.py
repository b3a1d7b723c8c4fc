"""One robot's agent logic without sockets: sensors and mocap in, command, state and telemetry out.

Per control tick the simulator's SENSOR message is the agent's clock. Mocap packets are applied
after the odometry prediction up to the SENSOR time, then the controller runs. In lockstep the
mocap works one tick ahead, so at SENSOR(k) the frames published before tick k have certainly
arrived and those published at tick k may or may not have: only the former are used, the rest
wait for the next SENSOR, so the result never depends on which datagram the OS delivered first.
A frame is published `mocap_latency_frames` (L) ticks after its capture, so the frames used at
SENSOR(k) are those numbered < k - L. Peer
estimates (STATE) are used from two ticks on: a peer sends STATE(k - 2) before its COMMAND(k - 1),
which the simulator awaits before SENSOR(k), so STATE(k - 2) is certainly here at SENSOR(k) and a
newer one may or may not be. They are applied before the mocap frames, which are newer.

The estimator and the controller are plug-ins (``testbed.plugin``): the core feeds the
estimator (``predict`` with the tick's odometry, ``correct`` per mocap packet due), hands the
controller an ``Observation`` and collects what it recorded (``values``). Their exceptions are
caught here: the robot is held (halt reason USER_CODE) for the rest of the run and ``fault``
says what raised, where; the caller reports it once (FAULT).
"""

from __future__ import annotations

import numpy as np

from ..control.base import Pose
from ..mocap.frames import MocapTransform
from ..plugin import Estimate, Observation, Odometry, Outputs
from ..plugin.loading import package_root, user_frame
from ..plugin.types import finite_command
from ..protocol.codec import (MAX_MAP_CELLS, BeaconsMsg, CommandMsg, CoverageMapMsg, FaultPart, GoalMsg, HaltReason,
                              MeasurementMsg, SlamEstimateMsg, StateMsg, TelemetryMsg, TrackMsg, covariance_upper)

_HALTS = {"mocap_stale": HaltReason.MOCAP_STALE, "mocap_lost": HaltReason.MOCAP_LOST}


class Fault:
    """What a plug-in raised: part (FaultPart), t_s, tick, and ``text`` ('Class.step raised
    Type: message (file:line)')."""

    def __init__(self, part: FaultPart, plugin, exc: BaseException, t_s: float, tick: int, doing: str):
        self.part, self.t_s, self.tick = part, t_s, tick
        where = user_frame(exc, package_root(type(plugin)))
        self.text = f"{type(plugin).__name__}.{doing} raised {type(exc).__name__}: {exc}" + (f" ({where})" if where else "")


class _Odometry:
    """SENSOR counts to the plug-in API's Odometry (wheel speeds from the count differences)."""

    def __init__(self, counts_per_m: float):
        self.counts_per_m = counts_per_m
        self.last: tuple[float, int, int] | None = None

    def __call__(self, msg) -> Odometry:
        lc, rc, t = msg.left_counts, msg.right_counts, msg.time_s
        last, self.last = self.last, (t, lc, rc)
        if last is None or not t > last[0]:
            vl = vr = 0.0
        else:
            k = 1.0 / (self.counts_per_m * (t - last[0]))
            vl, vr = (lc - last[1]) * k, (rc - last[2]) * k
        return Odometry(lc, rc, vl, vr, tuple(msg.gyro_radps))


class AgentCore:
    """fusion_centre: a ``testbed.tracking.FusionCentre`` when this agent is a tracking team's
    fusion centre (then ``outbox`` collects, per SENSOR, the GOALs and the TRACK it produced)."""

    def __init__(self, robot_index: int, estimator, controller, transform: MocapTransform,
                 lockstep: bool = True, fusion_centre=None, mocap_latency_frames: int = 0, counts_per_m: float = 1.0):
        self.index = robot_index
        self.mocap_latency_frames = mocap_latency_frames
        self.estimator = estimator
        self.controller = controller
        self.outputs = Outputs(getattr(controller, "scalars", ()))
        self.values: list = []         # what the controller recorded this tick (plug-in Outputs items)
        self.fault: Fault | None = None
        self.odometry = _Odometry(counts_per_m)
        self.mocap_received = 0
        self._fresh_mocap: Pose | None = None
        self.estimate: Estimate | None = None
        self.transform = transform
        self.lockstep = lockstep
        self.pending_mocap: list = []
        self.pending_states: list[StateMsg] = []
        self._sensor_times: list[float] = []   # the last two SENSOR times (lockstep STATE rule)
        self.peers: dict[int, Pose] = {}
        self.mocap_pose: np.ndarray | None = None     # last own pose accepted, arena frame
        self.halt_reason = HaltReason.NONE
        self.halts = 0
        self.halt_log: list[tuple[float, str]] = []
        self.deadline_misses = 0
        self.fusion_centre = fusion_centre
        self.pending_measurements: list[MeasurementMsg] = []
        self.pending_goals: list[GoalMsg] = []
        self.goals_applied = 0
        self.outbox: list = []

    def on_mocap(self, packet) -> None:
        self.pending_mocap.append(packet)

    def on_measurement(self, msg: MeasurementMsg) -> None:
        if self.fusion_centre is not None:
            self.pending_measurements.append(msg)

    def on_goal(self, msg: GoalMsg) -> None:
        if msg.robot_index == self.index:
            self.pending_goals.append(msg)

    def on_state(self, msg: StateMsg) -> None:
        if msg.robot_index == self.index:
            return
        if self.lockstep:
            self.pending_states.append(msg)
        else:
            self.peers[msg.robot_index] = msg.pose

    def on_sensor(self, msg, state: bool = True, telemetry: bool = True) -> tuple[CommandMsg, StateMsg | None, TelemetryMsg | None]:
        """Advance to the SENSOR's time and decide this tick's command; the STATE and the
        TELEMETRY of the tick too, unless the caller does not want them this tick (None then:
        they are sent at their own rates, and building a message validates every field)."""
        t = msg.time_s
        odometry = self.odometry(msg)
        self._fresh_mocap = None
        if self.fault is None:
            try:
                self.estimator.predict(t, odometry)
            except Exception as exc:
                self._fail(FaultPart.ESTIMATOR, self.estimator, exc, t, msg.tick, "predict")
        if self.lockstep:
            # STATEs up to the SENSOR two ticks back, oldest first (see the module docstring).
            horizon = self._sensor_times[0] if len(self._sensor_times) == 2 else -1.0
            ready = sorted((m for m in self.pending_states if m.time_s <= horizon), key=lambda m: m.time_s)
            self.pending_states = [m for m in self.pending_states if m.time_s > horizon]
            for m in ready:
                self.peers[m.robot_index] = m.pose
            self._sensor_times = (self._sensor_times + [t])[-2:]
        published_before = msg.tick - self.mocap_latency_frames
        due = [p for p in self.pending_mocap if not self.lockstep or p.frame < published_before]
        self.pending_mocap = [p for p in self.pending_mocap if self.lockstep and p.frame >= published_before]
        for pkt in due:
            self._apply_mocap(t, pkt, msg.tick)

        # A GOAL planned at t_k acts from the next tick on, whichever datagram the OS handed over
        # first (the fusion centre sends its GOALs before its COMMAND, so they are queued by then).
        due_goals = [g for g in self.pending_goals if not self.lockstep or g.time_s < t]
        self.pending_goals = [g for g in self.pending_goals if self.lockstep and g.time_s >= t]
        for g in due_goals:
            if self.controller.set_goal(g.goal_x_m, g.goal_y_m):
                self.goals_applied += 1

        if self.fault is None:
            try:
                self.estimate = self.estimator.estimate(t)
                if not isinstance(self.estimate, Estimate):
                    raise TypeError(f"returned {type(self.estimate).__name__}, not a testbed.plugin.Estimate")
            except Exception as exc:
                self._fail(FaultPart.ESTIMATOR, self.estimator, exc, t, msg.tick, "estimate")
        est = self.estimate
        if self.fault is not None:
            reason = HaltReason.USER_CODE
        elif est.calibrating:
            reason = HaltReason.CALIBRATING
        else:
            reason = _HALTS.get(est.halt, HaltReason.NONE)
        if reason != self.halt_reason and reason in (HaltReason.MOCAP_STALE, HaltReason.MOCAP_LOST):
            self.halts += 1
            self.halt_log.append((t, reason.name.lower()))
        v = w = 0.0
        if reason == HaltReason.NONE:
            obs = Observation(t, msg.tick, est, self._fresh_mocap, odometry, dict(self.peers))
            try:
                cmd = finite_command(self.controller.step(obs, self.outputs), f"{type(self.controller).__name__}.step")
                v, w = float(cmd.v_mps), float(cmd.omega_radps)
            except Exception as exc:
                self._fail(FaultPart.CONTROLLER, self.controller, exc, t, msg.tick, "step")
                reason = HaltReason.USER_CODE
        self.halt_reason = reason
        self.values = self.outputs.clear()
        self.outbox = self._fuse(msg.tick, t) if self.fusion_centre is not None else []
        command = CommandMsg(self.index, msg.tick, v, w, halt_reason=reason)
        if not (state or telemetry):
            return command, None, None
        p = est.pose if est is not None else Pose(0.0, 0.0, 0.0)
        x, y, yaw = p.x_m, p.y_m, p.yaw_rad
        cov = covariance_upper(est.covariance) if est is not None else (1.0, 0.0, 0.0, 1.0, 0.0, 1.0)
        calibrating = bool(est is not None and est.calibrating)
        if state:
            state = StateMsg(self.index, t, x, y, yaw, cov, calibrating=calibrating, halted=reason != HaltReason.NONE)
        if telemetry:
            mz = self.mocap_pose if self.mocap_pose is not None else (np.nan, np.nan, np.nan)
            c = self._counters()
            telemetry = TelemetryMsg(
                self.index, msg.tick, t, x, y, yaw, cov, float(mz[0]), float(mz[1]), float(mz[2]), v, w,
                mocap_received=self.mocap_received, yaw_rejections=c.get("yaw_rejections", 0),
                deadline_misses=self.deadline_misses, halts=self.halts, gate_rejections=c.get("gate_rejections", 0),
                relocks=c.get("relocks", 0), mocap_unusable=c.get("mocap_unusable", 0), halt_reason=reason,
                calibrating=calibrating,
            )
        return command, state or None, telemetry or None

    def _counters(self) -> dict:
        try:
            return {k: int(v) for k, v in dict(self.estimator.counters()).items()}
        except Exception:  # a counter is a report, not worth a fault of its own
            return {}

    def _fail(self, part: FaultPart, plugin, exc: BaseException, t: float, tick: int, doing: str) -> None:
        if self.fault is None:
            self.fault = Fault(part, plugin, exc, t, tick, doing)

    def _fuse(self, tick: int, t: float) -> list:
        """Fuse the measurements taken at or before this tick (the simulator sends a period's
        before its SENSOR) with the sensors' poses known now, and plan the next period."""
        due = [m for m in self.pending_measurements if m.tick <= tick]
        if not due:
            return []
        self.pending_measurements = [m for m in self.pending_measurements if m.tick > tick]
        # Imported here: the tracking library pulls in filterpy and scipy (about 1 s of start-up)
        # that only a fusion centre's agent needs.
        from .tracking_link import measurement_vector
        fc = self.fusion_centre
        latest = {m.sensor_index: m for m in sorted(due, key=lambda m: m.tick)}
        poses = {}
        for i in fc.sensors:
            if i == self.index:
                e = self.estimate
                if e is not None and e.valid:  # before its first mocap pose the estimate is no pose at all
                    poses[i] = np.array([e.pose.x_m, e.pose.y_m, e.pose.yaw_rad], dtype=float)
            elif i in self.peers:
                p = self.peers[i]
                poses[i] = np.array([p.x_m, p.y_m, p.yaw_rad])
        z = {i: measurement_vector(m, fc.sensors[i].model) for i, m in latest.items() if i in fc.sensors}
        step = fc.step(max(m.time_s for m in due), z, poses)
        target = due[0].target_index
        out: list = [GoalMsg(i, t, float(g[0]), float(g[1])) for i, g in sorted(step.goals.items())]
        for g in out:
            self.on_goal(g)
        x = step.x
        out.append(TrackMsg(target, step.n_observations, max(m.tick for m in due), step.t_s, float(x[0]), float(x[1]),
                            float(x[2]), float(x[3]), TrackMsg.upper(step.P), max(0.0, step.objective)))
        return out

    def coverage_map_msg(self, tick: int, t_s: float) -> CoverageMapMsg | None:
        """The controller's own coverage map as a COVERAGE_MAP, or None if it keeps none. A grid
        too large for one datagram is sent every s-th cell (the recording is a picture)."""
        cmap = self.controller.coverage_map()
        if cmap is None:
            return None
        levels = cmap.levels_u8()
        stride = 1
        while levels[::stride, ::stride].size > MAX_MAP_CELLS:
            stride += 1
        return CoverageMapMsg.from_levels(self.index, tick, t_s, cmap.c_star, levels[::stride, ::stride])

    def _apply_mocap(self, t: float, pkt, tick: int) -> None:
        # The thesis robots took the other robots' poses from the same mocap packet.
        self.mocap_received += 1
        usable = pkt.usable()
        others = [j for j in range(len(usable)) if usable[j] and j != self.index]
        if others:
            arena = self.transform.to_arena(pkt.poses[others])
            for j, row in zip(others, arena):
                self.peers[j] = Pose(float(row[0]), float(row[1]), float(row[2]))
        # The packet's own entry (MocapPacket.own_pose), on the usable rows found above.
        own = pkt.poses[self.index].copy() if pkt.receiver_id == self.index and usable[self.index] else None
        if self.fault is not None:
            return
        pose = None
        if own is not None:
            a = self.transform.to_arena(np.asarray(own, dtype=float))
            pose = Pose(float(a[0]), float(a[1]), float(a[2]))
        try:
            accepted = self.estimator.correct(t, pose)
        except Exception as exc:
            self._fail(FaultPart.ESTIMATOR, self.estimator, exc, t, tick, "correct")
            return
        if accepted and pose is not None:
            self.mocap_pose = (pose.x_m, pose.y_m, pose.yaw_rad)
            self._fresh_mocap = pose


class SlamAgentCore(AgentCore):
    """The SLAM robot's agent: EKF-SLAM on its own odometry and the BEACONS datagrams, no mocap.

    slam: a ``testbed.slam.onboard.OnboardSlam``; schedule: the mission's ``SlamSchedule``;
    controller: the ``slam`` plug-in (``testbed.control.slam.Slam``). Per SENSOR(k): odometry prediction to t_k; the BEACONS of
    ticks <= k (the simulator sends BEACONS(k) before SENSOR(k) on the same socket, so it is here)
    update the estimate, and each is answered, after planning, with a SLAM_ESTIMATE in ``outbox``;
    the controller follows the plan on the SLAM estimate. Mocap packets are not used (counted in
    ``mocap_ignored``): mocap only scores the run, on the simulator's side. The robot stands still
    while the gyro is calibrated and until the mission's first step; it stops after the last.
    """

    def __init__(self, robot_index: int, controller, transform: MocapTransform, slam, schedule,
                 lockstep: bool = True, counts_per_m: float = 1.0):
        super().__init__(robot_index, None, controller, transform, lockstep=lockstep, counts_per_m=counts_per_m)
        self.slam, self.schedule = slam, schedule
        self.pending_beacons: list[BeaconsMsg] = []
        self.mocap_ignored = 0
        self.unscheduled_beacons = 0   # BEACONS whose tick is no mission step, or came while calibrating

    def on_mocap(self, packet) -> None:
        self.mocap_ignored += 1

    def on_beacons(self, msg: BeaconsMsg) -> None:
        if msg.robot_index == self.index:
            self.pending_beacons.append(msg)

    def on_sensor(self, msg, state: bool = True, telemetry: bool = True) -> tuple[CommandMsg, StateMsg | None, TelemetryMsg | None]:
        """As AgentCore.on_sensor: the tick's STATE and TELEMETRY only when the caller wants them."""
        t = msg.time_s
        slam = self.slam
        odometry = self.odometry(msg)
        slam.add_odometry(t, msg.left_counts, msg.right_counts, list(msg.gyro_radps))
        due = sorted((b for b in self.pending_beacons if b.tick <= msg.tick), key=lambda b: b.tick)
        self.pending_beacons = [b for b in self.pending_beacons if b.tick > msg.tick]
        self.outbox = []
        for b in due:
            step = self.schedule.step_at(b.tick)
            if step is None or slam.calibrating:
                self.unscheduled_beacons += 1
                continue
            est = slam.add_beacons(b.observations)
            left = self.schedule.steps_left(step)
            decision = slam.plan(left) if left > 0 else None
            if decision is None:
                self.controller.stop()
            else:
                self.controller.set_plan(t, float(est.pose[2]), decision.turn_rate_radps, slam.model.speed_mps)
            plan = decision.plan if decision else None
            self.outbox.append(SlamEstimateMsg(
                self.index, b.tick, b.time_s, step, est.beacon_ids, tuple(est.mean.tolist()),
                SlamEstimateMsg.upper(est.cov), plan.turn_rates_radps if plan else (),
                plan.objective if plan is not None and plan.objective is not None else None,
                decision.plan_time_s if decision else 0.0, tuple(float(v) for v in slam.dead_reckoning)))
        reason = HaltReason.CALIBRATING if slam.calibrating else HaltReason.NONE
        self.halt_reason = reason
        est = slam.estimate
        x, y, yaw = (float(v) for v in est.pose)
        if reason == HaltReason.NONE:
            obs = Observation(t, msg.tick, Estimate(Pose(x, y, yaw), est.cov[:3, :3]), None, odometry, {})
            cmd = self.controller.step(obs, self.outputs)
            v, w = float(cmd.v_mps), float(cmd.omega_radps)
        else:
            v, w = 0.0, 0.0
        cov = covariance_upper(est.cov[:3, :3])
        command = CommandMsg(self.index, msg.tick, v, w, halt_reason=reason)
        state_msg = StateMsg(self.index, t, x, y, yaw, cov, calibrating=slam.calibrating,
                             halted=reason != HaltReason.NONE) if state else None
        telemetry_msg = TelemetryMsg(self.index, msg.tick, t, x, y, yaw, cov, np.nan, np.nan, np.nan, v, w,
                                     deadline_misses=self.deadline_misses, halt_reason=reason,
                                     calibrating=slam.calibrating) if telemetry else None
        return command, state_msg, telemetry_msg
