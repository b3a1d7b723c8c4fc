"""An outside agent without a socket: a datagram in, the datagrams to send out.

``AgentCore.on_datagram(data, addr)`` is the whole agent of docs/protocol.md for one robot: the
receiver rules (``datagrams.Receiver``), the handshake (START, its run id), and per SENSOR(k) the
tick of section 6.1: the estimator's ``predict`` with the tick's odometry, the peers' STATEs and
the mocap packets due (lockstep: STATEs stamped t(k-2) or earlier and frames numbered < k - L, so
the answer never depends on which datagram the OS handed over first; the later ones wait for the
next SENSOR), ``correct`` per packet, ``estimate``, then the controller unless the estimate says
stand still. What it sends for the tick goes out in the order 6.1 asks: FAULT, VALUES,
TELEMETRY, STATE, and COMMAND(k) last, the agent's "tick done".

User code (the controller, the estimator) that raises or returns no finite command is reported
once (FAULT) and the robot held (halt reason USER_CODE) while every SENSOR is still answered,
so the run goes on and says what failed.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Sequence
from dataclasses import dataclass, field

from ..plugin import Command, Controller, Estimate, Estimator, Observation, Odometry, Outputs, Pose
from ..plugin.loading import package_root, user_frame
from ..plugin.types import finite_command
from ..plugin.wire import values_messages
from ..protocol import (ClockMode, CommandMsg, FaultMsg, FaultPart, GoalMsg, HaltReason, HelloMsg, Message, MocapPacket,
                        ProtocolError, Role, SensorMsg, ShutdownMsg, ShutdownReason, StartMsg, StateMsg, TelemetryMsg,
                        covariance_upper)
from .datagrams import Receiver, Sender
from .run_info import Address, RunInfo

#: One datagram to send: its bytes and where to.
Datagram = tuple[bytes, Address]

_HALTS = {"mocap_stale": HaltReason.MOCAP_STALE, "mocap_lost": HaltReason.MOCAP_LOST}


@dataclass(frozen=True, slots=True)
class CoreConfig:
    """What the agent of robot ``index`` needs to know of the run besides endpoints.json.

    - n_robots: the run's robot count (indices and mocap packets are checked against it).
    - counts_per_m: the encoder scale (``Setup.robot.limits.counts_per_m``).
    - mocap_latency_frames: the scenario's ``mocap.latency_frames`` L (frames < k - L are due at SENSOR(k)).
    - share_to: the robots whose agents take this one's STATE, every ``share_every`` ticks.
    - telemetry_every: TELEMETRY every that many ticks and on the run's last tick (0: none).
    - run_ticks: the run's length in ticks (its last tick is first_tick + run_ticks - 1), if known.
    - fusion_index: a tracking run's fusion centre (GOALs come only from it), else None.
    """

    index: int
    n_robots: int
    counts_per_m: float
    mocap_latency_frames: int = 0
    share_to: tuple[int, ...] = ()
    share_every: int = 1
    telemetry_every: int = 0
    run_ticks: int | None = None
    fusion_index: int | None = None

    @classmethod
    def from_scenario(cls, scn, index: int) -> CoreConfig:
        """The run's settings for robot ``index`` from its resolved scenario. STATE goes where
        section 6.1 says the reference agents send theirs: to every agent whose controller reads
        its peers, a tracking run's fusion centre, and every other outside program."""
        fusion = scn.fusion_index if scn.tracking.enabled else None
        share_to = tuple(j for j, r in enumerate(scn.robots) if j != index and (
            r.drive == "external" or r.drive == "agent" and (r.agent.controller_class.uses_peers or j == fusion)))
        hz = scn.physics.control_hz
        robot = scn.robots[index]
        return cls(index, len(scn.robots), float(robot.model.encoder.counts_per_m), int(scn.mocap.latency_frames),
                   share_to, max(1, round(hz / robot.agent.share_hz)), max(1, round(hz / scn.outputs.record_hz)),
                   int(round(scn.duration_s * hz)), fusion)


@dataclass(frozen=True, slots=True)
class Fault:
    """What user code did wrong: part (controller / estimator), tick, t_s, and the text
    'Type: message (file:line)' the FAULT carries."""

    part: FaultPart
    tick: int
    t_s: float
    text: str


@dataclass(frozen=True)
class Summary:
    """How an outside agent's run went.

    ticks: SENSORs answered. mocap_packets: mocap packets taken. faults: the FAULT texts sent
    (at most one). dropped: datagrams refused, per kind (section 5). unused: valid datagrams of
    no use (a SENSOR before START, STATEs a controller does not read, ...). shutdown: the
    SHUTDOWN reason that ended it, None when the simulator fell silent instead.
    """

    ticks: int
    mocap_packets: int
    faults: tuple[str, ...]
    dropped: dict[str, int] = field(default_factory=dict)
    unused: int = 0
    shutdown: ShutdownReason | None = None


class AgentCore:
    """Robot ``config.index``'s agent: ``controller`` and ``estimator`` are the plug-ins it hosts."""

    def __init__(self, info: RunInfo, config: CoreConfig, controller: Controller, estimator: Estimator) -> None:
        self.info, self.config = info, config
        self.index = i = config.index
        self.controller, self.estimator = controller, estimator
        self.sender = Sender(info, i)
        self.receiver = Receiver(info, i, config.n_robots, config.fusion_index)
        self.sim = info.find(Role.SIM).address
        self.me = info.find(Role.AGENT, i)
        recorders = [e.address for e in info.endpoints if e.role == Role.RECORDER]
        self.recorder = recorders[0] if recorders else None
        agents = {e.robot_index: e.address for e in info.endpoints if e.role == Role.AGENT}
        self.share_to = [agents[j] for j in config.share_to if j in agents]
        self.uses_peers = bool(getattr(controller, "uses_peers", False))
        self.outputs = Outputs(tuple(getattr(controller, "scalars", ())))
        self.session = secrets.randbits(32)  # its HELLOs' session: a restarted program is a new one (5.2)
        self.started = False
        self.done = False
        self.lockstep = True
        self.first_tick = 0
        self.shutdown: ShutdownReason | None = None
        self.sim_heard = 0          # datagrams taken from the simulator (the caller's silence watch)
        self.ticks = 0
        self.mocap_packets = 0      # taken
        self.mocap_applied = 0      # due at a SENSOR and applied (TELEMETRY's count: it does not depend on timing)
        self.unused = 0
        self.fault: Fault | None = None
        self._fault_sent = False
        self.estimate: Estimate | None = None
        self.peers: dict[int, Pose] = {}
        self.halt_reason = HaltReason.NONE
        self.halts = 0
        self._last_tick = 0
        self._odometry: tuple[float, int, int] | None = None
        self._mocap_pose: Pose | None = None   # the last own pose the estimator accepted
        self._pending_mocap: list[MocapPacket] = []
        self._pending_states: list[StateMsg] = []
        self._pending_goals: list[GoalMsg] = []
        self._sensor_times: list[float] = []   # the last two SENSOR times (the lockstep STATE rule)

    # ------------------------------------------------------------------ datagrams

    def hello(self) -> Datagram:
        """The HELLO to send (every 0.2 s) until ``started``."""
        return self._out(HelloMsg(Role.AGENT, self.index, self.me.port, self.session), self.sim)

    def stop(self) -> list[Datagram]:
        """A halted COMMAND (reason shutdown) for the newest tick: what an agent sends when it
        stops without a SHUTDOWN (the simulator fell silent, the program is interrupted)."""
        return [self._out(CommandMsg(self.index, self._last_tick, 0.0, 0.0, HaltReason.SHUTDOWN), self.sim)]

    def on_datagram(self, data: bytes, addr: Address) -> list[Datagram]:
        """Everything to send in answer to one datagram from ``addr``, in order."""
        if self.done:
            return []
        got = self.receiver.accept(data, addr)
        if got is None:
            return []
        sender, msg = got
        if sender.role == Role.SIM:
            self.sim_heard += 1
        if isinstance(msg, StartMsg):
            if msg.run_id != self.info.run_id:  # a START replayed from another run
                self.receiver.dropped["replay"] += 1
            elif not self.started:
                self.started, self.lockstep, self.first_tick = True, msg.mode == ClockMode.LOCKSTEP, msg.first_tick
            return []
        if isinstance(msg, ShutdownMsg):
            self.done, self.shutdown = True, ShutdownReason(msg.reason)
            return self.stop()
        if isinstance(msg, SensorMsg):
            if not self.started:  # 6.1: SENSOR is ignored until START
                self.unused += 1
                return []
            return self._tick(msg)
        if isinstance(msg, MocapPacket):
            self.mocap_packets += 1
            self._pending_mocap.append(msg)
        elif isinstance(msg, StateMsg) and self.uses_peers:
            if self.lockstep:
                self._pending_states.append(msg)
            else:
                self.peers[msg.robot_index] = msg.pose
        elif isinstance(msg, GoalMsg):
            self._pending_goals.append(msg)
        else:  # STATE for a controller that reads no peers, MEASUREMENT, BEACONS
            self.unused += 1
        return []

    def summary(self) -> Summary:
        return Summary(self.ticks, self.mocap_packets, (self.fault.text,) if self.fault else (),
                       dict(self.receiver.dropped), self.unused, self.shutdown)

    # ------------------------------------------------------------------ the tick

    def _tick(self, msg: SensorMsg) -> list[Datagram]:
        t, k = msg.time_s, msg.tick
        self._last_tick = k
        self.ticks += 1
        odometry = self._odometry_of(msg)
        fresh: Pose | None = None
        self._user(FaultPart.ESTIMATOR, self.estimator, k, t, lambda: self.estimator.predict(t, odometry))
        if self.lockstep:
            # Peers' STATEs first (they are older than the mocap frames), up to two SENSORs back.
            horizon = self._sensor_times[0] if len(self._sensor_times) == 2 else -1.0
            ready = sorted((s for s in self._pending_states if s.time_s <= horizon), key=lambda s: s.time_s)
            self._pending_states = [s for s in self._pending_states if s.time_s > horizon]
            for s in ready:
                self.peers[s.robot_index] = s.pose
            self._sensor_times = (self._sensor_times + [t])[-2:]
            before = k - self.config.mocap_latency_frames
            due = [p for p in self._pending_mocap if p.frame < before]
            self._pending_mocap = [p for p in self._pending_mocap if p.frame >= before]
            goals = [g for g in self._pending_goals if g.time_s < t]
            self._pending_goals = [g for g in self._pending_goals if g.time_s >= t]
        else:
            due, self._pending_mocap = self._pending_mocap, []
            goals, self._pending_goals = self._pending_goals, []
        for pkt in due:
            fresh = self._apply_mocap(t, k, pkt) or fresh
        for g in goals:
            self._user(FaultPart.CONTROLLER, self.controller, k, t,
                       lambda g=g: self.controller.set_goal(g.goal_x_m, g.goal_y_m))
        est = self._user(FaultPart.ESTIMATOR, self.estimator, k, t, lambda: _checked(self.estimator.estimate(t), t))
        if est is not None:
            self.estimate = est
        est = self.estimate

        if self.fault is not None:
            reason = HaltReason.USER_CODE
        elif est.calibrating:
            reason = HaltReason.CALIBRATING
        else:
            reason = _HALTS.get(est.halt, HaltReason.NONE)
        cmd = Command(0.0, 0.0)
        if reason == HaltReason.NONE:
            obs = Observation(t, k, est, fresh, odometry, dict(self.peers))
            name = f"{type(self.controller).__name__}.step"
            got = self._user(FaultPart.CONTROLLER, self.controller, k, t,
                             lambda: finite_command(self.controller.step(obs, self.outputs), name))
            if got is None:
                reason = HaltReason.USER_CODE
            else:
                cmd = got
        if reason != self.halt_reason and reason in (HaltReason.MOCAP_STALE, HaltReason.MOCAP_LOST):
            self.halts += 1
        self.halt_reason = reason
        v, w = (float(cmd.v_mps), float(cmd.omega_radps)) if reason == HaltReason.NONE else (0.0, 0.0)

        out: list[Datagram] = []
        if self.fault is not None and not self._fault_sent:
            f = self.fault
            out.append(self._out(FaultMsg(self.index, f.tick % 2**32, f.t_s, f.part, f.text), self.sim))
            self._fault_sent = True
        items = self.outputs.clear()
        if items and self.recorder is not None:
            # Outputs refused at the controller's own call what VALUES cannot carry (test_outputs.py)
            out += [self._out(m, self.recorder) for m in values_messages(self.index, k, t, items)]
        if est is not None:
            pose = est.pose.wrapped()
            cov = covariance_upper(est.covariance)
            halted = reason != HaltReason.NONE
            last = self.config.run_ticks is not None and k == self.first_tick + self.config.run_ticks - 1
            every = self.config.telemetry_every
            if self.recorder is not None and every and (k % every == 0 or last):
                out.append(self._out(self._telemetry(k, t, pose, cov, v, w, reason, est.calibrating), self.recorder))
            if self.share_to and k % self.config.share_every == 0:
                state = StateMsg(self.index, t, pose.x_m, pose.y_m, pose.yaw_rad, cov, calibrating=est.calibrating,
                                 halted=halted)
                out += [self._out(state, a) for a in self.share_to]
        out.append(self._out(CommandMsg(self.index, k, v, w, reason), self.sim))
        return out

    def _odometry_of(self, msg: SensorMsg) -> Odometry:
        """Wheel speeds from the count differences since the previous SENSOR (0 at the first)."""
        last, self._odometry = self._odometry, (msg.time_s, msg.left_counts, msg.right_counts)
        vl = vr = 0.0
        if last is not None and msg.time_s > last[0]:
            scale = 1.0 / (self.config.counts_per_m * (msg.time_s - last[0]))
            vl, vr = (msg.left_counts - last[1]) * scale, (msg.right_counts - last[2]) * scale
        return Odometry(msg.left_counts, msg.right_counts, vl, vr, tuple(msg.gyro_radps))

    def _apply_mocap(self, t: float, k: int, pkt: MocapPacket) -> Pose | None:
        """One packet: the other entries the thesis receiver keeps become peers' poses; the own
        entry (or None) goes to the estimator. The own pose when the estimator accepted it."""
        self.mocap_applied += 1
        usable = pkt.usable()
        to_arena = self.info.mocap_to_arena.to_arena
        own = None
        for j, row in enumerate(pkt.poses):
            if usable[j]:
                pose = Pose(*to_arena(float(row[0]), float(row[1]), float(row[2])))
                if j == self.index:
                    own = pose
                else:
                    self.peers[j] = pose
        if self.fault is not None:
            return None
        accepted = self._user(FaultPart.ESTIMATOR, self.estimator, k, t, lambda: self.estimator.correct(t, own))
        if accepted and own is not None:
            self._mocap_pose = own
            return own
        return None

    def _telemetry(self, k: int, t: float, pose: Pose, cov: Sequence[float], v: float, w: float, reason: HaltReason,
                   calibrating: bool) -> TelemetryMsg:
        try:
            c = {key: int(n) for key, n in dict(self.estimator.counters()).items()}
        except Exception:  # a report, not worth a fault of its own
            c = {}
        m = self._mocap_pose or Pose(math.nan, math.nan, math.nan)
        return TelemetryMsg(self.index, k, t, pose.x_m, pose.y_m, pose.yaw_rad, cov, m.x_m, m.y_m, m.yaw_rad, v, w,
                            mocap_received=self.mocap_applied % 2**32, yaw_rejections=c.get("yaw_rejections", 0),
                            halts=self.halts, gate_rejections=c.get("gate_rejections", 0), relocks=c.get("relocks", 0),
                            mocap_unusable=c.get("mocap_unusable", 0), halt_reason=reason, calibrating=calibrating)

    def _user(self, part: FaultPart, plugin: object, k: int, t: float, call):
        """``call()``'s value, or None once user code has failed (the first failure is kept)."""
        if self.fault is not None:
            return None
        try:
            return call()
        except Exception as exc:
            where = user_frame(exc, package_root(type(plugin)))
            text = f"{type(exc).__name__}: {exc}" + (f" ({where})" if where else "")
            self.fault = Fault(part, k, t, text)
            return None

    def _out(self, msg: Message, to: Address) -> Datagram:
        return (self.sender.encode(msg), to)


def _checked(est: object, t: float) -> Estimate:
    """The estimator's answer if the protocol can carry it (a STATE validates every field)."""
    if not isinstance(est, Estimate):
        raise TypeError(f"estimate() returned {type(est).__name__}, not a testbed.plugin.Estimate")
    try:
        p = est.pose
        StateMsg(0, t, p.x_m, p.y_m, p.yaw_rad, covariance_upper(est.covariance))
    except ProtocolError as exc:
        raise ValueError(f"estimate() returned an estimate the protocol cannot carry: {exc}") from None
    return est


__all__ = ["AgentCore", "CoreConfig", "Datagram", "Fault", "Summary"]
