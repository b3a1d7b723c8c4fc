"""The simulator process of a distributed run, and the launcher of the others.

`testbed run` on a scenario with agents runs this in its own process: it picks the ports,
writes endpoints.json, spawns the mocap and one agent process per `drive: agent` robot, waits
(bounded) for every process's HELLO (outside programs for `drive: external` robots included),
sends START, and is then the master clock:

lockstep, per control tick k:  wait for the mocap's TICK_DONE(k - 1) (it has published the frame
    captured at tick k - 1); SENSOR(k) -> every agent; step physics for tick k while the agents
    compute; TRUTH(k + 1) -> mocap; wait for every live agent's COMMAND(k), which acts from tick
    k + 1 (a missing one is a deadline miss: the firmware keeps the last command until its
    watchdog stops the robot). Every wait is bounded.
realtime: the same messages, paced by a deadline loop at the control rate; commands are applied
    as they arrive and never waited for.
tracking (tracking.enabled): every period, each sensor's MEASUREMENT(k) from the true poses goes
    to the fusion centre's agent (and the sensor's own) before SENSOR(k); its TRACK reports are
    scored against the truth here (error, NEES).
slam (slam.enabled): every mission step, the SLAM robot's BEACONS(k) from its true pose go to its
    agent before SENSOR(k); its SLAM_ESTIMATE reports are scored against the truth here.

The recorder runs in this process too (its own UDP endpoint for the agents' reports): logging is batched,
so it costs the loop little, and the recording shares the simulator's clock exactly.
At the end, or on Ctrl-C / SIGTERM, every process gets SHUTDOWN, stragglers are terminated,
and the recording and metrics.json are written.
"""

from __future__ import annotations

import gc
import os
import secrets
import subprocess
import sys
import threading
import time
from functools import partial
from pathlib import Path

import numpy as np

from .._signals import interrupts_as_keyboard_interrupt
from ..drive.script import make_drive
from ..expectations.catalogue import wanted_series
from ..expectations.series import RunSeries, SeriesMonitor
from ..metrics import RunMetrics
from ..run_outputs import write_metrics
from ..plugin.wire import items_of
from ..protocol.codec import (PROTOCOL_VERSION, ClockMode, CommandMsg, FaultMsg, FaultPart, HelloMsg, Role, SensorMsg, ShutdownMsg,
                              ShutdownReason, StartMsg, TelemetryMsg, TickDoneMsg, CoverageMapMsg, GoalMsg, SlamEstimateMsg,
                              TrackMsg, TruthMsg, ValuesMsg, covariance_matrix, MAX_GYRO_SAMPLES)
from ..scenario import Scenario, dump_scenario, load_scenario
from ..scenario.plugins import declared_scalars
from ..tick_loop import Participant, RecordingMonitor, SafetyMonitor, ScriptedDrives, run_ticks
from ..protocol.acceptance import Peer
from ..protocol.signing import Signing
from ..transport.endpoints import EndpointInfo, write_endpoints
from ..transport.inprocess import LocalEndpoint, LocalNetwork, Node
from ..transport.udp import Endpoint
from .clock import DeadlineClock
from .config import mocap_transform, seeds, spawn_window, spawned_wait_s
from .run_signing import CHILD_ENV, run_key, signing_doc
from .counters import read_counters, read_other_versions, read_schedule
from .ports import CHILD_SOCKET_ENV, NATNET_SOCKETS_ENV, reserve, resolve


class RunError(RuntimeError):
    """The run could not start (a process did not come up) or lost a vital process."""


class StartupTimeout(RunError):
    """A process did not say HELLO within its wait (SHUTDOWN reason 3, timeout)."""


class _Robot:
    """Per-robot bookkeeping of the simulator for agent-driven robots."""

    def __init__(self, index: int, rid: str, drive: str):
        self.index, self.id, self.drive = index, rid, drive
        self.proc: subprocess.Popen | None = None
        self.alive = True
        self.silent = False
        self.consecutive_misses = 0
        self.deadline_misses = 0
        self.commands = 0
        self.telemetry: TelemetryMsg | None = None
        self.err_sq_pos = 0.0
        self.err_sq_yaw = 0.0
        self.err_n = 0
        self.events: list[dict] = []
        self.fault: str | None = None          # what its plug-in raised (FAULT), once
        self.values: dict[str, list] = {}      # scalar name -> [count, sum, min, max, last]


def _gyro_for_packet(samples: np.ndarray) -> tuple:
    """At most MAX_GYRO_SAMPLES per SENSOR: average consecutive blocks when there are more."""
    n = len(samples)
    if n <= MAX_GYRO_SAMPLES:
        return tuple(samples.tolist())
    k = -(-n // MAX_GYRO_SAMPLES)
    return tuple(float(x) for x in np.add.reduceat(samples, np.arange(0, n, k)) / np.diff(np.append(np.arange(0, n, k), n)))


def run_distributed(scn: Scenario, out_dir: str | Path, progress: bool = True, viewer: str | None = None) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.resolved.yaml").write_text(dump_scenario(scn))
    rt = scn.runtime
    taken: set = set()
    held: dict = {}  # the spawned children's sockets, bound here until each child takes its own
    sim_addr = (rt.host, resolve(rt.host, rt.sim_port, taken))
    rec_addr = (rt.host, resolve(rt.host, rt.recorder_port, taken))
    mocap_addr = (rt.host, reserve(rt.host, scn.mocap.port, taken, held))
    infos = [EndpointInfo(Role.SIM, None, *sim_addr), EndpointInfo(Role.MOCAP, None, *mocap_addr),
             EndpointInfo(Role.RECORDER, None, *rec_addr)]
    robots = [_Robot(i, r.id, r.drive) for i, r in enumerate(scn.robots)]
    agent_addr: dict[int, tuple[str, int]] = {}
    for r, spec in zip(robots, scn.robots):
        if r.drive in ("agent", "external"):
            host = spec.agent.host
            # An external agent's program binds its own port: that one can only be probed.
            port = reserve(host, spec.agent.port, taken, held) if r.drive == "agent" else resolve(host, spec.agent.port, taken)
            agent_addr[r.index] = (host, port)
            infos.append(EndpointInfo(Role.AGENT, r.index, *agent_addr[r.index]))
    # Random, not the seed: a run's datagrams must not pass for another run's (START, signatures).
    run_id = secrets.randbits(32)
    key = run_key(scn, out)
    nat = scn.mocap.natnet
    natnet_addrs: tuple = ()
    if nat.enabled:
        # Bound before endpoints.json names them: a client's NAT_CONNECT, sent at once, waits in
        # the socket for the mocap process instead of meeting a closed port (it is not resent).
        natnet_addrs = ((nat.host, reserve(nat.host, nat.command_port, taken, held)),
                        (nat.host, reserve(nat.host, nat.data_port, taken, held, shared=bool(nat.multicast_group))))
    natnet = None if not nat.enabled else {
        "host": nat.host, "command_port": natnet_addrs[0][1], "data_port": natnet_addrs[1][1],
        "multicast_group": nat.multicast_group, "version": nat.version}
    write_endpoints(out / "endpoints.json", infos, run_id=run_id, signing=signing_doc(scn),
                    mocap_to_arena=mocap_transform(scn).to_json(), natnet=natnet)
    peers = {i.address: Peer(i.role, i.robot_id) for i in infos}
    n = len(scn.robots)
    signing = None if key is None else Signing(key, run_id, scn.runtime.signing.replay_window_s)
    fusion = scn.fusion_index if scn.tracking.enabled else None
    run = _Run(scn, out, robots, sim_addr, agent_addr, mocap_addr, progress, run_id, key)
    run.viewer = viewer
    run.held, run.natnet_addrs = held, natnet_addrs
    endpoint = Endpoint
    if scn.runtime.transport == "inprocess":
        for sock in held.values():  # the nodes run here, on in-memory endpoints: no socket to hand over
            sock.close()
        held.clear()
        run.network = LocalNetwork()
        endpoint = partial(LocalEndpoint, run.network)
    try:
        with endpoint(*sim_addr, me=Peer(Role.SIM), peers=peers, n_robots=n, signing=signing) as ep, \
                endpoint(*rec_addr, me=Peer(Role.RECORDER), peers=peers, n_robots=n, fusion_index=fusion, signing=signing) as rec_ep:
            run.ep, run.rec_ep = ep, rec_ep
            return run.execute()
    finally:
        for sock in held.values():  # those never handed over (in-process, or a run that ended early)
            sock.close()


class _Run:
    def __init__(self, scn, out, robots, sim_addr, agent_addr, mocap_addr, progress, run_id=0, key=None):
        self.scn, self.out, self.robots, self.sim_addr = scn, out, robots, sim_addr
        self.run_id, self.key = run_id, key
        self.agent_addr, self.mocap_addr = agent_addr, mocap_addr
        self.progress = progress
        self.procs: list[tuple[str, subprocess.Popen]] = []
        self.mocap_alive = True
        self.mocap_proc: subprocess.Popen | None = None
        self.mocap_misses = 0
        self.events: list[dict] = []
        self.truth_ring: dict[int, np.ndarray] = {}
        self.mocap_done = -1          # newest tick the mocap reported TICK_DONE for
        self._inbox: list = []        # COMMANDs received, not yet given to the firmware
        self.stale_commands = 0
        self.tracking = None          # TrackingMetrics of a tracking run
        self.series = RunSeries(set())  # the time series the expectations read (set by execute)
        self.slam = None              # the _SlamMonitor of a SLAM run (scores the reports)
        self.fusion_addr = None       # the fusion centre's address (tracking)
        self.start_msg = None         # sent again to a process whose HELLO comes after it
        self.viewer = None            # a live Rerun viewer the recording also streams to
        self.network = None           # runtime.transport inprocess: the LocalNetwork the nodes run on
        self._local_scn = None        # ... and the resolved scenario they read, as a process would
        self.held = {}                # address -> the bound socket of a child not spawned yet (ports.reserve)
        self.natnet_addrs = ()        # the mocap's NatNet (command, data) addresses in held, when it serves NatNet
        # robot index -> the scalars its controller declares (what its VALUES may summarise)
        self.scalars = {i: declared_scalars(r) for i, r in enumerate(scn.robots) if declared_scalars(r)}

    # ------------------------------------------------------------------ start-up
    def _spawn(self, module: str, *args) -> subprocess.Popen:
        name = f"{module}{'-' + str(args[0]) if args else ''}"
        if self.network is not None:
            return self._start_node(module, name, *args)
        cmd = [sys.executable, "-m", "testbed.runtime.process", module, str(self.out), *map(str, args), str(os.getpid())]
        if os.environ.get("TESTBED_PROFILE_CHILDREN"):
            # Developer aid: each child runs under cProfile and leaves DIR/<name>.prof.
            cmd[1:3] = ["-m", "cProfile", "-o", str(self.out / f"{name}.prof"), "-m", "testbed.runtime.process"]
        log = open(self.out / f"{name}.log", "wb")
        env = dict(os.environ) if self.key is None else {**os.environ, CHILD_ENV: self.key.hex()}
        # The sockets bound for it at launch (ports.reserve): the child's from now on, not ours.
        sock = self.held.pop(self.mocap_addr if module == "mocap_node" else self.agent_addr[args[0]])
        env[CHILD_SOCKET_ENV] = str(sock.fileno())
        socks = [sock]
        if module == "mocap_node" and self.natnet_addrs:
            natnet = [self.held.pop(a) for a in self.natnet_addrs]
            env[NATNET_SOCKETS_ENV] = ",".join(str(s.fileno()) for s in natnet)
            socks += natnet
        try:
            return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, env=env,
                                    pass_fds=tuple(s.fileno() for s in socks))
        finally:
            for s in socks:
                s.close()

    def _start_node(self, module: str, name: str, *args) -> Node:
        """runtime.transport inprocess: the node inside this process, where its process would be
        (the same service, from the same files, on a LocalEndpoint with the same rules)."""
        from ..transport.endpoints import read_run_info
        if self._local_scn is None:
            self._local_scn = load_scenario(self.out / "scenario.resolved.yaml")
        scn, info = self._local_scn, read_run_info(self.out / "endpoints.json")
        if module == "mocap_node":
            from .mocap_service import MocapService, mocap_endpoint
            host, port, rules = mocap_endpoint(scn, info)
            ep = LocalEndpoint(self.network, host, port, **rules)
            service, counters = MocapService(scn, info, ep), "mocap"
        else:
            from .agent_service import AgentService, agent_endpoint
            host, port, rules = agent_endpoint(scn, info, args[0])
            ep = LocalEndpoint(self.network, host, port, **rules)
            service, counters = AgentService(scn, args[0], info, ep), f"agent-{scn.robots[args[0]].id}"

        def handle(datagrams) -> int | None:
            for d in datagrams:
                rc = service.handle(d)
                if rc is not None:
                    node.log(service.summary)
                    return rc
            return None

        node = Node(self.network, ep, handle, counters_file=self.out / f"{counters}.counters.json",
                    log_file=self.out / f"{name}.log")
        ep.send(service.hello(), service.sim)
        return node

    def _start_processes(self) -> None:
        """Spawn the mocap and the agents, at most ``spawn_window()`` still starting at a time
        (the rest from _await_hellos, as HELLOs come in): forty processes importing at once on
        two cores all finish late together, and none would say HELLO within its wait."""
        self._to_spawn = [("mocap", None)] + [("agent", r.index) for r in self.robots if r.drive == "agent"]
        self._spawned_at: dict = {}  # each spawned process's wait for HELLO counts from its spawn
        self._spawn_next(spawn_window())
        for r in self.robots:
            if r.drive == "external" and self.scn.robots[r.index].agent.command:
                r.proc = self._launch_external(r)
                self.procs.append((f"external agent {r.id}", r.proc))

    def _launch_external(self, r) -> subprocess.Popen:
        """An external robot's ``agent.command``: its outside program, started for the user."""
        a = self.scn.robots[r.index].agent
        argv = [sys.executable if part == "{python}" else part for part in a.command]
        env = {**os.environ, "TESTBED_RUN_DIR": str(self.out.resolve()), "TESTBED_ROBOT_ID": r.id,
               "TESTBED_ROBOT_INDEX": str(r.index)}
        if self.scn.python_path:
            env["PYTHONPATH"] = os.pathsep.join([*self.scn.python_path, *filter(None, [os.environ.get("PYTHONPATH")])])
        log = open(self.out / f"external-{r.id}.log", "wb")
        try:
            return subprocess.Popen(argv, cwd=a.command_dir, stdin=subprocess.DEVNULL, stdout=log,
                                    stderr=subprocess.STDOUT, env=env)
        except OSError as exc:
            raise RunError(f"robot {r.id}: agent.command {list(a.command)} could not be started: {exc}") from None
        finally:
            log.close()

    def _spawn_next(self, n: int) -> None:
        n = max(0, n)
        for key in self._to_spawn[:n]:
            if key[0] == "mocap":
                self.mocap_proc = self._spawn("mocap_node")
                self.procs.append(("mocap", self.mocap_proc))
            else:
                r = self.robots[key[1]]
                r.proc = self._spawn("agent_node", r.index)
                self.procs.append((f"agent {r.id}", r.proc))
            self._spawned_at[key] = time.monotonic()
        del self._to_spawn[:n]

    def _await_hellos(self) -> None:
        rt = self.scn.runtime
        # In spawn order, so a timeout names the processes as they were started.
        need_spawned = [("mocap", None)] + [("agent", r.index) for r in self.robots if r.drive == "agent"]
        need_external = [("agent", r.index) for r in self.robots if r.drive == "external"]
        t0 = time.monotonic()
        next_note = t0  # say at once what an outside program must do, then every 10 s
        while need_spawned or need_external:
            for name, proc in self.procs:
                if proc.poll() is not None:
                    raise RunError(f"{name} process exited with code {proc.returncode} during start-up "
                                   f"(see its log in {self.out})")
            now = time.monotonic()
            elapsed = now - t0
            if need_external and now >= next_note:
                # The run is waiting on someone else's program: say for whom, where and how long.
                for _, i in need_external:
                    host, port = self.agent_addr[i]
                    print(f"waiting for the outside program of robot {self.robots[i].id}: HELLO to the simulator at "
                          f"{self.sim_addr[0]}:{self.sim_addr[1]}, listening on {host}:{port} "
                          f"({max(0.0, rt.external_wait_s - elapsed):.0f} s left; see {self.out / 'endpoints.json'})",
                          file=sys.stderr, flush=True)
                next_note = now + 10.0
            late = [key for key in need_spawned if key in self._spawned_at]
            if late and (now - min(self._spawned_at[key] for key in late) > rt.startup_timeout_s
                         or now - min(self._spawned_at.values()) > spawned_wait_s(self.scn)):
                names = ", ".join("mocap" if k == "mocap" else f"agent {self.robots[i].id}" for k, i in late)
                raise StartupTimeout(f"{len(late)} of {len(self.procs)} spawned processes did not say HELLO within "
                               f"{rt.startup_timeout_s:g} s: {names}. On a busy or small machine, raise "
                               f"runtime.startup_timeout_s (e.g. --set runtime.startup_timeout_s=120); their logs are in {self.out}")
            if need_external and elapsed > rt.external_wait_s:
                missing = [self.robots[i].id for _, i in need_external]
                other = self.ep.other_versions
                why = (f"; {sum(other.values())} datagrams of protocol version {', '.join(map(str, sorted(other)))} "
                       f"came from the run's addresses and were dropped: this run speaks version {PROTOCOL_VERSION} "
                       f"(docs/protocol.md, section 9 says what changed)") if other else ""
                raise StartupTimeout(f"external agent(s) {missing} did not say HELLO within {rt.external_wait_s:g} s "
                               f"(they must listen where endpoints.json says and send HELLO to the sim); "
                               f"raise runtime.external_wait_s to wait longer{why}")
            for d in self.ep.poll(0.1):
                self._check_shutdown(d)
                if isinstance(d.message, HelloMsg):
                    m = d.message
                    key = ("mocap", None) if m.role == Role.MOCAP else ("agent", m.robot_index)
                    for pending in (need_spawned, need_external):
                        if key in pending:
                            pending.remove(key)
            self._spawn_next(spawn_window() - sum(key in self._spawned_at for key in need_spawned))

    def _broadcast(self, msg) -> None:
        self.ep.send(msg, self.mocap_addr)
        for addr in self.agent_addr.values():
            self.ep.send(msg, addr)

    # ------------------------------------------------------------------ main loop
    def execute(self) -> dict:
        scn = self.scn
        begin = time.perf_counter()
        self.startup_s = None  # wall time from here to the first tick (every process started)
        # The children first: their imports (about a second of CPU each) overlap the world's
        # and the recorder's set-up here instead of following it.
        self._start_processes()
        warming = None
        if scn.tracking.enabled:
            # The planners' compiled kernels, compiled (a machine's first run: seconds) or loaded
            # from numba's cache on a thread while the children import and say HELLO, and done
            # before START: the fusion centre's agent then loads them from the cache, and its
            # first plan is no deadline miss.
            from ..tracking.simulation import warm_up
            warming = threading.Thread(target=warm_up, name="tracking-warm-up", daemon=True)
            warming.start()
        try:
            # Imported here, after the spawn: PyBullet and the compiled firmware load while the
            # children import, not before they start.
            from ..sim.simulator import Simulator
            sim = Simulator(scn, rng=np.random.default_rng(seeds(scn)["sim"]))
            from ..recording.recorder import Recorder
            self.monitor = monitor = coverage_monitor(scn)
            recorder = Recorder(self.out / "recording.rrd", scn, sim.world.geometry,
                                recording_id=f"{scn.name}-seed{scn.seed}", coverage=monitor,
                                viewer=self.viewer) if scn.outputs.recording else None
        except BaseException:
            self._shutdown(ShutdownReason.ERROR, 0)
            raise
        metrics = RunMetrics([r.id for r in scn.robots], [o.id for o in scn.obstacles],
                             np.array([o.position_m for o in scn.obstacles]), scn.arena.size_m,
                             1.0 / scn.physics.control_hz)
        # The tick's participants, in the order they act (testbed.tick_loop).
        self.series = series = RunSeries(wanted_series(scn))
        participants = [ScriptedDrives(sim, {i: make_drive(r) for i, r in enumerate(scn.robots) if r.drive in ("script", "idle")}),
                        _AgentSafety(self, metrics),
                        SeriesMonitor(series, [r.id for r in scn.robots], [o.position_m for o in scn.obstacles])]
        if scn.tracking.enabled:
            tracking = _TrackingParticipant(self, recorder)
            self.tracking = tracking.metrics
            participants.append(tracking)
        if scn.slam.enabled:
            beacons = _SlamBeacons(self)
            self.slam = _SlamMonitor(self, recorder, beacons)
            participants += [beacons, self.slam]
        if monitor is not None:
            participants.append(_CoverageParticipant(self, monitor, recorder))
        if recorder:
            participants.append(RecordingMonitor(recorder))
        n_ticks = int(round(scn.duration_s * scn.physics.control_hz))
        lockstep = scn.runtime.clock == "lockstep"
        interrupted, error, reason = False, None, ShutdownReason.END_OF_RUN
        wall0 = time.perf_counter()
        bar = _progress(scn.duration_s, self.progress)
        try:
            with interrupts_as_keyboard_interrupt():
                self._await_hellos()
                if warming is not None:
                    warming.join()
                self.start_msg = StartMsg(self.run_id, ClockMode.LOCKSTEP if lockstep else ClockMode.REALTIME,
                                          len(scn.robots), 0, 0.0, float(scn.physics.control_hz), float(scn.physics.hz),
                                          float(scn.physics.control_hz), scn.runtime.tick_timeout_s)
                self._broadcast(self.start_msg)
                # Everything allocated so far lives for the whole run: keep the cyclic GC from
                # rescanning it (the recorder's and PyBullet's heaps) in every collection.
                gc.freeze()
                wall0 = time.perf_counter()
                self.startup_s = wall0 - begin
                clock = (_LockstepClock if lockstep else _RealtimeClock)(self, sim, recorder, n_ticks)
                run_ticks(sim, n_ticks, clock, participants, bar)
                self._drain_reports(recorder, wait_s=0.2)
        except KeyboardInterrupt:
            interrupted, reason = True, ShutdownReason.INTERRUPTED
        except RunError as exc:
            error = str(exc)
            reason = ShutdownReason.TIMEOUT if isinstance(exc, StartupTimeout) else ShutdownReason.ERROR
        finally:
            wall = time.perf_counter() - wall0
            sim_t = sim.t_s
            self._shutdown(reason, int(round(sim_t * scn.physics.control_hz)))
            if bar is not None:
                bar.n = round(sim_t, 2)
                bar.close()
            if recorder:
                recorder.close(sim_t)
            result = self._result(sim, sim_t, wall, interrupted, error)
            for p in participants:
                p.finish(result)
            write_metrics(self.out, result, scn, series)
            sim.close()
        if error and sim_t == 0:
            raise RunError(error)
        return result

    def _watch_processes(self, t: float) -> None:
        for r in self.robots:
            if r.proc is not None and r.alive and r.proc.poll() is not None:
                r.alive = False
                ev = {"t_s": round(t, 6), "process": f"agent {r.id}", "event": f"exited with code {r.proc.returncode}"}
                r.events.append(ev)
                self.events.append(ev)
        if self.mocap_proc is not None and self.mocap_alive and self.mocap_proc.poll() is not None:
            self.mocap_alive = False
            self.events.append({"t_s": round(t, 6), "process": "mocap",
                                "event": f"exited with code {self.mocap_proc.returncode}"})

    def _pump(self, timeout_s: float) -> None:
        """Receive what is there (waiting up to timeout_s for something): TICK_DONE marks the
        mocap's progress, COMMANDs queue for _await_commands; nothing else is taken here."""
        for d in self.ep.poll(timeout_s):
            m = d.message
            self._check_shutdown(d)
            # The endpoint let through only what each sender may send (protocol.acceptance).
            if isinstance(m, TickDoneMsg) and m.role == Role.MOCAP:
                self.mocap_done = max(self.mocap_done, m.tick)
            elif isinstance(m, CommandMsg):
                self._inbox.append(m)
            elif isinstance(m, FaultMsg):
                self._on_fault(m)
            elif isinstance(m, HelloMsg) and self.start_msg is not None:
                # Its START was lost (or it restarted): START again, to where it listens.
                addr = self.mocap_addr if m.role == Role.MOCAP else self.agent_addr.get(m.robot_index)
                if addr is not None:
                    self.ep.send(self.start_msg, addr)
            else:
                self.ep.discard()

    def _on_fault(self, m: FaultMsg) -> None:
        """A robot's own code failed: its agent holds it from now on; the run reports it (exit 3)."""
        r = self.robots[m.robot_index]
        if r.fault is not None:
            self.ep.discard("replay")  # one per run and robot; another is not news
            return
        r.fault = m.text
        ev = {"t_s": round(m.time_s, 6), "process": f"agent {r.id}",
              "event": f"{FaultPart(m.part).name.lower()} failed, robot stopped: {m.text}"}
        r.events.append(ev)
        self.events.append(ev)

    def _check_shutdown(self, d) -> None:
        """Any process of the run may end it with SHUTDOWN (reason error) when it fails."""
        m = d.message
        if isinstance(m, ShutdownMsg) and m.reason == ShutdownReason.ERROR:
            s = d.sender
            who = f"agent {self.robots[s.robot_index].id}" if s.robot_index is not None else str(s)
            raise RunError(f"{who} ended the run with SHUTDOWN (error) at tick {m.tick}")

    def _await_mocap(self, k: int) -> None:
        rt = self.scn.runtime
        if not self.mocap_alive or self.mocap_misses >= rt.silent_after_misses:
            # A dead or silent mocap is not waited for; one TICK_DONE makes it waited for again.
            self._pump(0.0)
        else:
            deadline = time.monotonic() + rt.tick_timeout_s
            while self.mocap_done < k and time.monotonic() < deadline:
                self._pump(max(0.0, deadline - time.monotonic()))
        if self.mocap_done >= k:
            self.mocap_misses = 0
        else:
            self.mocap_misses += 1

    def _apply(self, sim, msg: CommandMsg, k: int, lockstep: bool = True) -> bool:
        """Deliver a command to the firmware; True if it answers tick k. In lockstep a command
        for another tick is dropped (counted): applying it would make the run depend on timing."""
        i = msg.robot_index
        if lockstep and msg.tick != k:
            self.stale_commands += 1
            self.ep.discard()
            return False
        r = self.robots[i]
        sim.set_command(i, msg.v_mps, msg.omega_radps)
        r.commands += 1
        r.silent = False
        return msg.tick == k

    def _await_commands(self, sim, k: int) -> None:
        rt = self.scn.runtime
        waiting = {i for i in self.agent_addr if self.robots[i].alive and not self.robots[i].silent}
        got: set = set()
        deadline = time.monotonic() + rt.tick_timeout_s
        while True:
            inbox, self._inbox = self._inbox, []
            for m in inbox:
                if self._apply(sim, m, k):
                    got.add(m.robot_index)
            self._watch_dead(waiting)
            if not (waiting - got) or time.monotonic() >= deadline:
                break
            self._pump(max(0.0, deadline - time.monotonic()))
        self._count_misses(got, k)

    def _drain_commands(self, sim, k: int) -> None:
        """Realtime: apply whatever commands arrived; a robot that answered neither this tick
        nor the previous one missed its deadline."""
        self._pump(0.0)
        inbox, self._inbox = self._inbox, []
        got = set()
        for m in inbox:
            if self._apply(sim, m, k, lockstep=False) or m.tick == k - 1:
                got.add(m.robot_index)
        self._count_misses(got, k)

    def _watch_dead(self, waiting: set) -> None:
        for i in list(waiting):
            r = self.robots[i]
            if r.proc is not None and r.proc.poll() is not None:
                waiting.discard(i)

    def _count_misses(self, got: set, k: int) -> None:
        limit = self.scn.runtime.silent_after_misses
        for i in self.agent_addr:
            r = self.robots[i]
            if i in got:
                r.consecutive_misses = 0
                continue
            if not r.alive:  # a dead agent is reported once, as an exit, not as a miss per tick
                continue
            r.deadline_misses += 1
            r.consecutive_misses += 1
            if r.consecutive_misses == limit and not r.silent:
                r.silent = True
                ev = {"t_s": round(k / self.scn.physics.control_hz, 6), "process": f"agent {r.id}",
                      "event": f"silent: {limit} consecutive deadline misses"}
                r.events.append(ev)
                self.events.append(ev)

    def _drain_reports(self, recorder, wait_s: float = 0.0) -> None:
        """What the agents report to the recorder: TELEMETRY, COVERAGE_MAP, and a fusion
        centre's TRACK and GOAL copies; each only from the address that may send it."""
        datagrams = self.rec_ep.poll(wait_s) if wait_s else self.rec_ep.recv_all()
        for d in datagrams:
            m = d.message
            # Each only from the process that may send it: the endpoint checked (protocol.acceptance).
            if type(m) is TrackMsg:
                truth = self.truth_ring.get(m.tick)
                P = m.matrix()[:2, :2]
                rejected_before = self.tracking.rejected
                sensor_xy = None if truth is None else truth[self.scn.sensor_indices, :2]
                scored = self.tracking.add(m.time_s, (m.x_m, m.y_m), P, None if truth is None else truth[m.target_index, :2],
                                           sensor_xy)
                if self.tracking.rejected > rejected_before:
                    self.rec_ep.discard()
                if scored:
                    self.series.add("series.tracking.error_m", m.time_s, scored[0])
                    self.series.add("series.tracking.nees", m.time_s, scored[1])
                if scored and recorder:
                    dist = dict(zip(self.tracking.sensor_ids, np.hypot(*(sensor_xy - truth[m.target_index, :2]).T).tolist()))
                    recorder.add_track(m.time_s, np.array([m.x_m, m.y_m]), P, *scored, m.objective_m2, dist)
                continue
            if type(m) is SlamEstimateMsg:
                if self.slam is None or not self.slam.score(m):
                    self.rec_ep.discard()
                continue
            if type(m) is GoalMsg:
                if recorder:
                    recorder.add_goal(m.time_s, self.robots[m.robot_index].id, m.robot_index, (m.goal_x_m, m.goal_y_m))
                continue
            if type(m) is ValuesMsg:
                self._on_values(m, recorder)
                continue
            if type(m) is CoverageMapMsg:
                if recorder:
                    recorder.log_heatmap(m.time_s, m.levels(), entity=f"coverage/robots/{self.robots[m.robot_index].id}")
                continue
            if not isinstance(m, TelemetryMsg):
                continue
            r = self.robots[m.robot_index]
            r.telemetry = m
            truth = self.truth_ring.get(m.tick)
            err = float("nan")
            if truth is not None and not m.calibrating:
                dx, dy = m.x_m - truth[m.robot_index, 0], m.y_m - truth[m.robot_index, 1]
                dyaw = (m.yaw_rad - truth[m.robot_index, 2] + np.pi) % (2 * np.pi) - np.pi
                err = float(np.hypot(dx, dy))
                self.series.add(f"series.robots.{r.id}.estimation_error_m", m.time_s, err)
                r.err_sq_pos += dx * dx + dy * dy
                r.err_sq_yaw += dyaw * dyaw
                r.err_n += 1
            if recorder:
                recorder.add_telemetry(m.robot_index, m.time_s, np.array([m.x_m, m.y_m, m.yaw_rad]),
                                       covariance_matrix(m.covariance),
                                       np.array([m.mocap_x_m, m.mocap_y_m, m.mocap_yaw_rad]), (m.v_mps, m.omega_radps), err)

    def _on_values(self, m: ValuesMsg, recorder) -> None:
        """What a robot's controller recorded: scalars into its series and summary, all into the recording."""
        r = self.robots[m.robot_index]
        declared = self.scalars.get(m.robot_index, ())
        items = items_of(m)
        for it in items:
            if it.kind != "scalar":
                continue
            if it.name not in declared:  # an outside program's own name: drawn, not summarised
                continue
            v = it.value
            st = r.values.setdefault(it.name, [0, 0.0, v, v, v])
            st[0] += 1
            st[1] += v
            st[2], st[3], st[4] = min(st[2], v), max(st[3], v), v
            self.series.add(f"series.robots.{r.id}.{it.name}", m.time_s, v)
        if recorder:
            recorder.add_values(m.robot_index, m.time_s, items)

    def _shutdown(self, reason, tick: int) -> None:
        for _ in range(1 if self.network is not None else 3):  # in-process nothing is lost
            self._broadcast(ShutdownMsg(reason, tick))
            if self.network is None:
                time.sleep(0.05)
        deadline = time.monotonic() + 5.0
        for name, proc in self.procs:
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.terminate()
                try:
                    proc.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()

    def _result(self, sim, sim_t, wall, interrupted, error) -> dict:
        """The run's own part of metrics.json; the participants add theirs (safety metrics'
        robots first: the agents' figures go into those entries, see _AgentFigures)."""
        scn = self.scn
        return {
            "scenario": scn.name, "seed": scn.seed, "clock": scn.runtime.clock, "transport": scn.runtime.transport,
            "interrupted": interrupted, "error": error,
            "sim_time_s": sim_t, "wall_time_s": wall, "real_time_factor": sim_t / wall if wall > 0 else None,
            "startup_s": self.startup_s,
            "physics_hz": scn.physics.hz, "control_hz": scn.physics.control_hz,
            "process_events": self.events,
            "stale_commands_dropped": self.stale_commands,
            # Every process's: the children wrote theirs when they ended (before this).
            "datagram_counters": {"sim": self.ep.counters, "recorder": self.rec_ep.counters, **read_counters(self.out)},
            # who dropped datagrams of another protocol version, and of which (an outside program
            # written from another edition of docs/protocol.md): the warning names both versions
            "other_protocol_versions": {who: {str(v): n for v, n in versions.items()} for who, versions in
                                        {"sim": self.ep.other_versions, "recorder": self.rec_ep.other_versions,
                                         **read_other_versions(self.out)}.items() if versions},
            "final_poses": {r.id: [float(v) for v in sim.poses()[i]] for i, r in enumerate(scn.robots)},
            # realtime: the mocap's own deadline loop (testbed.runtime.clock); null in lockstep
            "mocap_schedule": read_schedule(self.out),
        }

    def agent_figures(self, summary: dict, sim_t: float) -> None:
        """Each agent robot's figures (from its TELEMETRY and the simulator's counts) into its
        entry of the safety metrics' ``robots``."""
        scn = self.scn
        ticks = int(round(sim_t * scn.physics.control_hz))
        for r in self.robots:
            entry = summary["robots"][r.id]
            entry["drive"] = r.drive
            if r.index not in self.agent_addr:
                continue
            tel = r.telemetry
            entry["agent"] = {
                "estimation_rms_position_m": float(np.sqrt(r.err_sq_pos / r.err_n)) if r.err_n else None,
                "estimation_rms_yaw_rad": float(np.sqrt(r.err_sq_yaw / r.err_n)) if r.err_n else None,
                "mocap_packets_received": tel.mocap_received if tel else 0,
                # lockstep: SENSOR(k) comes with the frames up to k - 1, so the last frame of a run
                # is never used; realtime: one frame per tick of wall time.
                "mocap_packets_expected": max(0, ticks - 1) if scn.runtime.clock == "lockstep" else ticks,
                "yaw_rejections": tel.yaw_rejections if tel else 0,
                "mocap_gate_rejections": tel.gate_rejections if tel else 0,
                "relocks": tel.relocks if tel else 0,
                # own entry untracked, or dropped by the thesis receiver rule (an exact 0.0)
                "mocap_unusable": tel.mocap_unusable if tel else 0,
                "deadline_misses": r.deadline_misses,
                "commands_received": r.commands,
                "halts": tel.halts if tel else 0,
                "halted_at_end": bool(tel.halted) if tel else None,
                "halt_reason_at_end": tel.halt_reason.name.lower() if tel else None,
                "process_events": r.events,
                "fault": r.fault,
            }
            if r.index in self.scalars:
                entry["values"] = {name: _summary(r.values.get(name)) for name in self.scalars[r.index]}


def _summary(st: list | None) -> dict:
    """A scalar's figures in metrics.json (robots.<id>.values.<name>)."""
    if not st:
        return {"count": 0, "last": None, "min": None, "max": None, "mean": None}
    return {"count": st[0], "last": st[4], "min": st[2], "max": st[3], "mean": st[1] / st[0]}


class _FullStackClock:
    """What lockstep and realtime share: the truth kept for scoring reports, dead processes
    noticed, SENSOR(k) to every agent, the agents' reports drained after the physics."""

    def __init__(self, run: _Run, sim, recorder, n_ticks: int):
        self.run, self.sim, self.recorder, self.n_ticks = run, sim, recorder, n_ticks
        self.last_gyro = np.zeros((len(run.robots), 0))

    def start(self, sim) -> None:
        pass

    def begin(self, k: int, t_s: float, truth) -> None:
        self.run._watch_processes(t_s)
        self.run.truth_ring[k] = truth.copy()
        self.run.truth_ring.pop(k - 200, None)

    def inputs(self, k: int, t_s: float) -> None:
        counts = self.sim.counts()
        ep = self.run.ep
        for i, addr in self.run.agent_addr.items():
            ep.send(SensorMsg(i, k, t_s, int(counts[i, 0]), int(counts[i, 1]), _gyro_for_packet(self.last_gyro[i])), addr)

    def after_physics(self, k: int, st) -> None:
        self.last_gyro = st.gyro_samples
        self.run._drain_reports(self.recorder)

    def end(self, k: int) -> None:
        pass


class _LockstepClock(_FullStackClock):
    """The simulator is the master clock: every wait bounded (docs/protocol.md 6.1)."""

    def start(self, sim) -> None:
        if self.n_ticks:
            self.run.ep.send(TruthMsg(0, sim.t_s, sim.poses()), self.run.mocap_addr)

    def begin(self, k: int, t_s: float, truth) -> None:
        super().begin(k, t_s, truth)
        # The frame captured at tick k - 1 reaches the agents before SENSOR(k): one frame of
        # transport latency, as a real camera system has, and the mocap's work overlaps the
        # physics instead of adding to every tick.
        if k:
            self.run._await_mocap(k - 1)

    def after_physics(self, k: int, st) -> None:
        # Physics stepped tick k while the agents computed: their COMMAND(k) acts from tick
        # k + 1 on, one control period of actuation latency, like a real robot's.
        if k + 1 < self.n_ticks:
            self.run.ep.send(TruthMsg(k + 1, st.t_s, st.pose), self.run.mocap_addr)
        self.run._await_commands(self.sim, k)
        super().after_physics(k, st)


class _RealtimeClock(_FullStackClock):
    """Every process on the wall clock: a deadline loop, commands applied as they arrive."""

    def __init__(self, run, sim, recorder, n_ticks):
        super().__init__(run, sim, recorder, n_ticks)
        self.deadlines = DeadlineClock(1.0 / run.scn.physics.control_hz)

    def begin(self, k: int, t_s: float, truth) -> None:
        super().begin(k, t_s, truth)
        self.run.ep.send(TruthMsg(k, t_s, truth), self.run.mocap_addr)

    def inputs(self, k: int, t_s: float) -> None:
        super().inputs(k, t_s)
        self.run._drain_commands(self.sim, k)

    def end(self, k: int) -> None:
        self.deadlines.wait_next()


class _AgentSafety(SafetyMonitor):
    """The safety metrics, with each agent robot's figures in its entry."""

    def __init__(self, run: _Run, metrics):
        super().__init__(metrics)
        self.run = run

    def finish(self, result: dict) -> None:
        super().finish(result)
        self.run.agent_figures(result, result["sim_time_s"])


class _TrackingParticipant(Participant):
    """Target tracking: each period's MEASUREMENTs from the true poses (a source, sent before
    SENSOR(k) on the same socket so the fusion centre has them when it handles SENSOR(k)); the
    true distances every tick; the TRACK reports scored by the run's report drain."""

    def __init__(self, run: _Run, recorder):
        from ..tracking.metrics import TrackingMetrics
        from .tracking_link import MeasurementSource
        scn = run.scn
        self.run, self.recorder = run, recorder
        self.source = MeasurementSource(scn, np.random.default_rng(seeds(scn)["tracking"]))
        self.target, self.sensors = scn.target_index, scn.sensor_indices
        self.metrics = TrackingMetrics([scn.robots[i].id for i in self.sensors])
        run.fusion_addr = run.agent_addr.get(scn.fusion_index)

    def before_physics(self, k, t_s, truth) -> None:
        if self.source.due(k):
            run = self.run
            for m in self.source.measure(k, t_s, truth):
                for addr in {run.fusion_addr, run.agent_addr.get(m.sensor_index)} - {None}:
                    run.ep.send(m, addr)

    def after_physics(self, st) -> None:
        self.metrics.add_true_poses(st.pose[self.sensors, :2], st.pose[self.target, :2])

    def finish(self, result: dict) -> None:
        scn = self.run.scn
        rho = {scn.robots[i].id: scn.robots[i].tracking.rho_m for i in self.sensors}
        result["tracking"] = {**self.metrics.summary(), "rho_m": rho}
        if self.metrics.t:
            from ..recording.tracking_summary import write_tracking_summary
            write_tracking_summary(self.run.out / "summary.png", self.metrics, rho,
                                   f"{scn.name}: final error {result['tracking']['final_error_m']:.3f} m",
                                   [r.id for r in scn.robots], scn.robots[self.target].id)


class _SlamBeacons(Participant):
    """Active SLAM's source: at each mission step, the SLAM robot's BEACONS from its true pose,
    sent before SENSOR(k) on the same socket, so the agent has them when it handles SENSOR(k)."""

    def __init__(self, run: _Run):
        from . import slam_link
        scn = run.scn
        self.run = run
        self.source = slam_link.BeaconSource(scn, np.random.default_rng(seeds(scn)["slam"]))
        self.addr = run.agent_addr.get(scn.slam_index)
        self.sent = 0

    def before_physics(self, k, t_s, truth) -> None:
        msg = self.source.measure(k, t_s, truth)
        if msg is not None and self.addr is not None:
            self.run.ep.send(msg, self.addr)
            self.sent += 1


class _SlamMonitor(Participant):
    """Active SLAM's monitor: the SLAM robot's true path, and the agent's SLAM_ESTIMATE reports
    (handed over by the run's report drain) scored against the truth; metrics.json's ``slam``, the
    recording and summary.png."""

    def __init__(self, run: _Run, recorder, beacons: _SlamBeacons):
        from ..slam.scoring import SlamScore
        from . import slam_link
        scn = run.scn
        self.run, self.recorder, self.beacons = run, recorder, beacons
        self.robot = scn.slam_index
        self.scorer = SlamScore(slam_link.beacons_xy(scn), [b.id for b in scn.slam.beacons])
        self.model = slam_link.planning_model(scn)
        self.true_path: list[np.ndarray] = []

    def after_physics(self, st) -> None:
        if st.tick % 10 == 0:
            self.true_path.append(st.pose[self.robot].copy())

    def score(self, m: SlamEstimateMsg) -> bool:
        """Score one report (False: of no use: another robot's, no truth kept for its tick, or a
        covariance that is not positive definite; counted in ``reports_rejected``)."""
        truth = self.run.truth_ring.get(m.tick)
        if m.robot_index != self.robot or truth is None:
            self.scorer.rejected += 1
            return False
        P = m.matrix()
        row = self.scorer.add(m.step, m.time_s, m.beacon_ids, m.mean, P, truth[self.robot], m.dead_reckoning,
                              m.objective, m.plan_time_s, m.planned_turn_rates_radps)
        if row is None:
            return False
        series = self.run.series
        series.add("series.slam.robot_error_m", m.time_s, row["robot_error_m"])
        series.add("series.slam.trace_per_state", m.time_s, row["trace_per_state"])
        series.add("series.slam.nees_per_state", m.time_s, row["nees"] / row["dof"])
        if self.recorder:
            from ..slam.onboard import planned_path
            plan = planned_path(np.asarray(m.mean[:3]), m.planned_turn_rates_radps, self.model.motion, self.model.speed_mps)
            self.recorder.add_slam(m.time_s, np.asarray(m.mean), P, m.beacon_ids, np.asarray(m.dead_reckoning), plan, row)
        return True

    def finish(self, result: dict) -> None:
        s = self.run.scn.slam
        result["slam"] = {"planner": s.planner, "beacons": len(s.beacons), "beacon_datagrams_sent": self.beacons.sent,
                          **self.scorer.summary()}
        if self.scorer.rows:
            from ..recording.slam_summary import write_slam_summary
            write_slam_summary(self.run.out / "summary.png", self.scorer, np.array(self.true_path).reshape(-1, 3), self.run.scn)


class _CoverageParticipant(Participant):
    """Coverage: the global map and the error from the true poses every tick, into the
    recording at its rates, and the coverage figures and summary.png at the end."""

    def __init__(self, run: _Run, monitor, recorder):
        self.run, self.monitor, self.recorder = run, monitor, recorder
        self.dt_s = 1.0 / run.scn.physics.control_hz
        self.heat_every = run.scn.heatmap_every_ticks

    def after_physics(self, st) -> None:
        e, dp, do = self.monitor.add(st.t_s, st.pose[:, :2], self.dt_s)
        self.run.series.add("series.coverage.error", st.t_s, e)
        rec = self.recorder
        if rec:
            if st.tick % rec.every == 0:
                rec.add_coverage(st.t_s, e, dp, do)
            if st.tick % self.heat_every == 0:
                rec.log_heatmap(st.t_s, self.monitor.heat_u8())

    def finish(self, result: dict) -> None:
        result["coverage"] = self.monitor.summary()
        if self.monitor.series_t:
            from ..recording.summary import write_summary
            write_summary(self.run.out / "summary.png", self.monitor, self.run.scn)


def coverage_monitor(scn):
    """The run's coverage monitor (None unless coverage is enabled). The r, R and R-hat levels
    drawn and counted are those of the first coverage robot (thesis: the same for every pair).
    tools/coverage_bounds.py reads its error floor from here too."""
    if not scn.coverage.enabled:
        return None
    from ..control.coverage import DEFAULTS
    from ..coverage.monitor import CoverageMonitor
    from ..coverage.params import SensingParams
    from .config import coverage_grid
    p = next(({**DEFAULTS, **r.agent.params} for r in scn.robots if r.agent.kind == "coverage"), DEFAULTS)
    return CoverageMonitor(coverage_grid(scn), scn.coverage.c_star, [r.id for r in scn.robots],
                           [SensingParams(r.sensing.peak, r.sensing.radius_m) for r in scn.robots],
                           {o.id: o.position_m for o in scn.obstacles}, float(p["r_m"]), float(p["R_m"]),
                           float(p["R_hat_m"]), scn.coverage.satisfactory_error,
                           error_area_m2=(scn.arena.size_m[0] * scn.arena.size_m[1]
                                          if scn.coverage.error_normaliser == "arena" else None))


def _progress(total_s, enabled):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=round(total_s, 2), unit="sim s", dynamic_ncols=True,
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}{postfix}]")
