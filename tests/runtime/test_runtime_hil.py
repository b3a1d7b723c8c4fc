"""Hardware-in-the-loop style: outside programs written from docs/protocol.md alone.

These tests deliberately do not import the project's codec: they pack and unpack bytes with
`struct` exactly as the protocol document specifies, like an outside engineer would.
"""

import hashlib
import hmac
import json
import math
import os
import random
import socket
import struct
import time

import numpy as np

from runtime_helpers import SCENARIOS, SimClock, free_port, processes_mentioning, wait_for

HEADER = struct.Struct("<4sHBBI")          # magic, version, type, reserved, seq
VERSION = 2                                # docs/protocol.md's title and section 9
SENSOR = struct.Struct("<HQdqqH")          # robot, tick, time_s, left, right, n gyro
COMMAND = struct.Struct("<HQddBB")         # robot, tick, v, omega, flags, halt reason
HELLO = struct.Struct("<BHHI")             # role, robot, listen port, session
T_SENSOR, T_COMMAND, T_HELLO, T_START, T_SHUTDOWN = 1, 3, 16, 17, 19
ROLE_AGENT = 2


def read_endpoints(run_dir):
    eps = json.loads((run_dir / "endpoints.json").read_text())["endpoints"]
    return {(e["role"], e["robot_id"]): (e["host"], e["port"]) for e in eps}


def decode_thesis_packet(data):
    vals = struct.unpack(f"<{len(data) // 4}f", data)
    n = (len(vals) - 2) // 3
    return [vals[3 * k:3 * k + 3] for k in range(n)], int(vals[3 * n]), int(vals[3 * n + 1])


TRAILER = struct.Struct("<BHIQ16s")        # sender role, robot, run id, timestamp us, tag (section 3.1)


class OutsideAgent:
    """The socket side of an outside agent for robot `robot`, as docs/protocol.md describes it:
    bind the port endpoints.json gives, say HELLO to the sim until START, then hand over every
    datagram (thesis mocap packets as type None) until SHUTDOWN or the deadline. When
    endpoints.json says the run signs, it signs what it sends and checks and strips what it gets
    (section 3.1), counting what fails in `self.refused`."""

    def __init__(self, out, robot):
        eps = read_endpoints(out)
        self.eps, self.robot, self.sim, self.me = eps, robot, eps[("sim", None)], eps[("agent", robot)]
        doc = json.loads((out / "endpoints.json").read_text())
        self.run_id = doc["run_id"]
        self.key = bytes.fromhex((out / doc["signing"]["key_file"]).read_text()) if doc["signing"]["required"] else None
        self.last_us = 0
        self.refused = 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(self.me)
        self.sock.settimeout(0.2)
        self.seq = 0
        self.session = random.getrandbits(32)  # drawn once, in every HELLO (section 4.11)

    def sign(self, data, project=True, key=None):
        if project:
            data = data[:7] + bytes([data[7] | 1]) + data[8:]
        self.last_us = max(time.time_ns() // 1000, self.last_us + 1)
        body = data + TRAILER.pack(ROLE_AGENT, self.robot, self.run_id, self.last_us, b"")[:-16]
        return body + hmac.new(key or self.key, body, hashlib.sha256).digest()[:16]

    def unsign(self, data):
        """The datagram without its trailer, or None when its tag is wrong."""
        body, tag = data[:-16], data[-16:]
        if not hmac.compare_digest(hmac.new(self.key, body, hashlib.sha256).digest()[:16], tag):
            return None
        data = data[:-TRAILER.size]
        return data[:7] + bytes([data[7] & ~1]) + data[8:] if data[:4] == b"TBED" else data

    def send(self, mtype, body, addr, sign=True):
        data = HEADER.pack(b"TBED", VERSION, mtype, 0, self.seq) + body
        self.sock.sendto(self.sign(data) if self.key and sign else data, addr)
        self.seq += 1

    def command(self, tick, v, w):
        self.send(T_COMMAND, COMMAND.pack(self.robot, tick, v, w, 0, 0), self.sim)

    def datagrams(self, timeout_s):
        """Yields (type, data, addr); type None for a thesis mocap packet."""
        started = False
        deadline = time.time() + timeout_s
        try:
            while time.time() < deadline:
                if not started:
                    self.send(T_HELLO, HELLO.pack(ROLE_AGENT, self.robot, self.me[1], self.session), self.sim)
                try:
                    data, addr = self.sock.recvfrom(65536)
                except socket.timeout:
                    continue
                if self.key is not None:
                    data = self.unsign(data)
                    if data is None:
                        self.refused += 1
                        continue
                if data[:4] != b"TBED":
                    yield None, data, addr
                    continue
                _, version, mtype, _, _ = HEADER.unpack_from(data)
                assert version == VERSION
                if mtype == T_SHUTDOWN:
                    return
                started = started or mtype in (T_START, T_SENSOR)
                yield mtype, data, addr
        finally:
            self.sock.close()


def test_external_agent_drives_its_robot_to_a_goal(launch):
    proc, out = launch(SCENARIOS / "external_robot.yaml", "--duration", "14", "--set", f"robots.r0.agent.port={free_port()}")
    wait_for(lambda: (out / "endpoints.json").exists(), 60, "endpoints.json")
    agent = OutsideAgent(out, 0)
    goal_arena = (3.0, 1.6)
    goal = (goal_arena[0] - 2.5, goal_arena[1] - 2.5)  # mocap frame: origin at the arena centre
    pose = None
    frames = []
    commands = 0
    for mtype, data, addr in agent.datagrams(120):
        if mtype is None:
            entries, frame, receiver = decode_thesis_packet(data)
            assert receiver == 0
            x, y, yaw_deg = entries[0]
            if not math.isnan(x) and x != 0 and y != 0 and yaw_deg != 0:  # the thesis receiver rule
                pose = (x, y, math.radians(yaw_deg))
            frames.append(frame)
        elif mtype == T_SENSOR:
            robot, tick, t, left, right, n = SENSOR.unpack_from(data, HEADER.size)
            v = w = 0.0
            if pose is not None:
                dx, dy = goal[0] - pose[0], goal[1] - pose[1]
                dist = math.hypot(dx, dy)
                err = (math.atan2(dy, dx) - pose[2] + math.pi) % (2 * math.pi) - math.pi
                if dist > 0.05:
                    w = max(-1.5, min(1.5, 2.5 * err))
                    v = 0.25 * min(1.0, dist / 0.3) if abs(err) < 0.6 else 0.0
            agent.command(tick, v, w)
            commands += 1
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr.decode()[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    x, y, _ = m["final_poses"]["r0"]
    assert math.hypot(x - goal_arena[0], y - goal_arena[1]) < 0.1, (x, y)
    assert commands == 1400
    assert m["robots"]["r0"]["agent"]["deadline_misses"] == 0
    assert m["robots"]["r0"]["agent"]["commands_received"] == 1400
    # The frame counter counts up by one per frame: no frame lost on loopback.
    assert np.all(np.diff(frames) == 1) and len(frames) == 1400
    assert processes_mentioning(str(out)) == []


def test_a_signing_outside_agent_drives_its_robot_and_forgeries_from_its_own_address_change_nothing(launch):
    """Section 3.1 from the document alone: the outside agent signs; the same socket (the right
    source address) also sends, each tick, an unsigned COMMAND, one signed with a wrong key and
    a replay of its previous signed COMMAND, all driving the robot away. None is taken."""
    proc, out = launch(SCENARIOS / "external_robot.yaml", "--duration", "8", "--set", "robots.r1.drive=idle",
                       "--set", "runtime.signing.enabled=true", "--set", f"robots.r0.agent.port={free_port()}")
    wait_for(lambda: (out / "endpoints.json").exists(), 60, "endpoints.json")
    agent = OutsideAgent(out, 0)
    goal = (1.8 - 2.5, 1.2 - 2.5)  # mocap frame; the robot starts at (1.0, 1.0) in the arena
    pose, last, commands = None, None, 0
    for mtype, data, addr in agent.datagrams(120):
        if mtype is None:
            entries, frame, receiver = decode_thesis_packet(data)
            x, y, yaw_deg = entries[0]
            if not math.isnan(x) and x != 0 and y != 0 and yaw_deg != 0:
                pose = (x, y, math.radians(yaw_deg))
        elif mtype == T_SENSOR:
            robot, tick, t, left, right, n = SENSOR.unpack_from(data, HEADER.size)
            v = w = 0.0
            if pose is not None:
                dx, dy = goal[0] - pose[0], goal[1] - pose[1]
                err = (math.atan2(dy, dx) - pose[2] + math.pi) % (2 * math.pi) - math.pi
                if math.hypot(dx, dy) > 0.05:
                    w = max(-1.5, min(1.5, 2.5 * err))
                    v = 0.2 if abs(err) < 0.6 else 0.0
            away = COMMAND.pack(0, tick, -0.5, 1.5, 0, 0)
            agent.send(T_COMMAND, away, agent.sim, sign=False)
            wrong = agent.sign(HEADER.pack(b"TBED", VERSION, T_COMMAND, 0, agent.seq) + away, key=b"\x01" * 32)
            agent.sock.sendto(wrong, agent.sim)
            agent.seq += 1
            if last is not None:
                agent.sock.sendto(last, agent.sim)
            last = agent.sign(HEADER.pack(b"TBED", VERSION, T_COMMAND, 0, agent.seq) + COMMAND.pack(0, tick, v, w, 0, 0))
            agent.sock.sendto(last, agent.sim)
            agent.seq += 1
            commands += 1
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr.decode()[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    assert agent.refused == 0, "a datagram of the run failed the outside agent's check"
    x, y, _ = m["final_poses"]["r0"]
    assert math.hypot(x - 1.8, y - 1.2) < 0.1, (x, y)
    c = m["datagram_counters"]["sim"]
    assert c["unsigned"] == commands and c["signature"] == commands and c["replay"] == commands - 1, c
    assert m["robots"]["r0"]["agent"]["commands_received"] == commands == 800


_SO_TIMESTAMPNS = 35  # Linux: the kernel stamps each datagram as it arrives (struct timespec)


def _stamped_receiver(sock: socket.socket):
    """recv(): (datagram, arrival time [s]), the kernel's stamp where the OS gives one: a test
    process kept off the CPU on a busy machine reads late, but its stamps stay true."""
    try:
        sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
    except OSError:
        return lambda: (sock.recv(65536), time.time())

    def recv():
        data, anc, _, _ = sock.recvmsg(65536, socket.CMSG_SPACE(16))
        for level, kind, raw in anc:
            if level == socket.SOL_SOCKET and kind == _SO_TIMESTAMPNS:
                sec, nsec = struct.unpack("qq", raw[:16])
                return data, sec + nsec * 1e-9
        return data, time.time()
    return recv


def test_realtime_mocap_stream_is_100hz_and_accurate(launch, tmp_path):
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(0.5)
    recv = _stamped_receiver(listener)
    port = listener.getsockname()[1]
    idle = [f"--set=robots.{r}.agent.controller=idle" for r in ("r0", "r1", "r2")]
    idle += [f"--set=robots.{r}.agent.params={{}}" for r in ("r0", "r1", "r2")]
    proc, out = launch(SCENARIOS / "realtime.yaml", "--duration", "8", f"--set=mocap.extra_destinations=['127.0.0.1:{port}']", *idle)
    arrivals, frames, poses = [], [], []

    def take(data, t):
        entries, frame, receiver = decode_thesis_packet(data)
        if receiver == 0:
            arrivals.append(t)
            frames.append(frame)
            poses.append(entries)
    try:
        deadline = time.time() + 90
        while time.time() < deadline and proc.poll() is None:
            try:
                take(*recv())
            except socket.timeout:
                continue
        listener.setblocking(False)  # what the kernel still holds for us after the run ended
        while True:
            try:
                take(*recv())
            except BlockingIOError:
                break
    finally:
        listener.close()
    proc.communicate(timeout=60)
    assert proc.returncode == 0
    # Realtime: every process paces itself, none yields to another (runtime.child_nice is lockstep's).
    for log in ("mocap_node.log", "agent_node-0.log"):
        assert f"priority: nice {os.nice(0)}" in (out / log).read_text(), log
    m = json.loads((out / "metrics.json").read_text())
    schedule = m["mocap_schedule"]
    arrivals = np.array(arrivals)
    assert len(arrivals) > 500
    assert schedule["deadlines"] >= len(arrivals) and schedule["period_s"] == 0.01
    # Skip the first second (processes warming up), then measure the rate on the arrival stamps:
    # the median slope of arrival time against packet count (Theil-Sen), so a few packets held up
    # by a busy machine at either end of the window do not pass for a faster or slower stream.
    keep = arrivals > arrivals[0] + 1.0
    a, f = arrivals[keep], np.array(frames)[keep]
    from scipy.stats import theilslopes
    rate = 1.0 / theilslopes(a, np.arange(len(a)))[0]
    assert abs(rate - 100.0) / 100.0 < 0.01, f"mocap rate {rate:.2f} Hz; the mocap's own schedule: {schedule}"
    assert np.all(np.diff(f) == 1), "frame counter must count up by one per frame"
    # Accuracy against the truth: the robots stand still, their true poses are in metrics.json.
    assert m["clock"] == "realtime"
    for k, rid in enumerate(("r0", "r1", "r2")):
        tx, ty, tyaw = m["final_poses"][rid]
        meas = np.array([p[k] for p in poses])
        err = np.hypot(meas[:, 0] + 2.5 - tx, meas[:, 1] + 2.5 - ty)
        assert np.mean(err) < 0.003, f"{rid}: mean mocap error {np.mean(err) * 1000:.1f} mm"
        dyaw = (np.radians(meas[:, 2]) - tyaw + np.pi) % (2 * np.pi) - np.pi
        assert np.mean(np.abs(dyaw)) < 0.02


def test_hostile_datagrams_at_every_port_are_dropped(launch):
    proc, out = launch(SCENARIOS / "waypoints3.yaml", "--duration", "8", progress=True)
    clock = SimClock(proc)
    clock.wait_past(0.5)  # every process has bound its socket and the run is under way
    targets = list(read_endpoints(out).values())
    rng = random.Random(1)
    valid_cmd = HEADER.pack(b"TBED", VERSION, T_COMMAND, 0, 0) + COMMAND.pack(0, 5, 9.0, 9.0, 0, 0)
    samples = [
        lambda: bytes(rng.getrandbits(8) for _ in range(rng.randrange(0, 200))),
        lambda: valid_cmd[: rng.randrange(0, len(valid_cmd))],                        # truncated
        lambda: b"TBEX" + valid_cmd[4:],                                                # wrong magic
        lambda: valid_cmd[:4] + struct.pack("<H", 9) + valid_cmd[6:],                  # wrong version
        lambda: HEADER.pack(b"TBED", VERSION, T_COMMAND, 0, 0) + COMMAND.pack(0, 5, float("nan"), 0.0, 0, 0),
        lambda: struct.pack("<11f", *([float("inf")] * 11)),                             # mocap-sized junk
        lambda: valid_cmd,                                                               # well formed, foreign sender
    ]
    sent = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        t_end = time.time() + 3.0
        while time.time() < t_end and sent < 20000:
            for addr in targets:
                s.sendto(samples[rng.randrange(len(samples))](), addr)
                sent += 1
            if sent % 200 == 0:
                time.sleep(0.005)
    assert proc.wait(timeout=120) == 0, clock.stderr_text()[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["process_events"] == [], "a process died"
    # Every process counted what reached it: the simulator, the recorder, the mocap and each agent.
    counters = m["datagram_counters"]
    assert sorted(counters) == ["agent-r0", "agent-r1", "agent-r2", "mocap", "recorder", "sim"]
    for who, c in counters.items():
        assert c["foreign"] > 0 and c["accepted"] + c["foreign"] <= c["received"], who
    assert any(w.startswith("agent-r1: datagrams dropped") for w in m["warnings"])
    for rid, r in m["robots"].items():
        # The foreign COMMAND (9 m/s) never reached robot 0's firmware, and nobody missed a tick.
        assert r["peak_speed_mps"] < 0.5, rid
        assert r["agent"]["deadline_misses"] == 0, rid
        assert r["agent"]["mocap_packets_received"] == 799
    assert processes_mentioning(str(out)) == []


GOAL = struct.Struct("<Hddd")                # robot, time_s, goal_x, goal_y (arena frame)
MEASUREMENT = struct.Struct("<HHQdBdd")      # sensor, target, tick, time_s, flags, range, bearing
T_MEASUREMENT, T_GOAL = 2, 7


def test_external_sensor_robot_follows_the_fusion_centres_goals(launch):
    """s2 of the tracking experiment is an outside program: it gets its MEASUREMENTs and the
    fusion centre's GOALs over UDP and drives to them; the team still tracks the target."""
    tracking = SCENARIOS.parent / "tracking" / "two_sensors.yaml"
    proc, out = launch(tracking, "--duration", "12", "--set", "robots.s2.drive=external",
                       "--set", f"robots.s2.agent.port={free_port()}", "--set", "runtime.external_wait_s=60")
    wait_for(lambda: (out / "endpoints.json").exists(), 60, "endpoints.json")
    agent = OutsideAgent(out, 2)
    sim, fusion = agent.sim, agent.eps[("agent", 1)]
    pose, goal = None, None
    goals, steps, measured = [], [], 0
    for mtype, data, addr in agent.datagrams(180):
        if mtype is None:
            entries, frame, receiver = decode_thesis_packet(data)
            x, y, yaw_deg = entries[2]
            if not math.isnan(x) and x != 0 and y != 0 and yaw_deg != 0:
                pose = (x + 2.5, y + 2.5, math.radians(yaw_deg))  # mocap origin: arena centre
        elif mtype == T_GOAL:
            assert addr == fusion
            robot, t, gx, gy = GOAL.unpack_from(data, HEADER.size)
            assert robot == 2
            goal = (gx, gy)
            goals.append(t)
            if pose is not None:
                steps.append(math.hypot(gx - pose[0], gy - pose[1]))
        elif mtype == T_MEASUREMENT:
            sensor, target, tick, t, flags, rng_m, bearing = MEASUREMENT.unpack_from(data, HEADER.size)
            assert (sensor, target, flags) == (2, 0, 3) and addr == sim and rng_m > 0
            measured += 1
        elif mtype == T_SENSOR:
            robot, tick, t, left, right, n = SENSOR.unpack_from(data, HEADER.size)
            v = w = 0.0
            if pose is not None and goal is not None:
                dx, dy = goal[0] - pose[0], goal[1] - pose[1]
                dist = math.hypot(dx, dy)
                err = (math.atan2(dy, dx) - pose[2] + math.pi) % (2 * math.pi) - math.pi
                if dist > 0.01:
                    if abs(err) > math.pi / 2:  # behind: reverse rather than turn round
                        err = (err + 2 * math.pi) % (2 * math.pi) - math.pi
                        err = err - math.pi if err > 0 else err + math.pi
                        dist = -dist
                    w = max(-1.5, min(1.5, 2.0 * err))
                    v = max(-0.12, min(0.12, 4.0 * dist)) * abs(math.cos(err))
            agent.command(tick, v, w)
    stdout, stderr = proc.communicate(timeout=60)
    m = json.loads((out / "metrics.json").read_text())
    # The scenario's claims hold but one: its rho margin is sized for the shipped waypoint
    # controller's lag, and this outside program's plain go-to-goal law lags more.
    failed = [r["metric"] for r in m["expectations"]["results"] if r["status"] == "fail"]
    assert proc.returncode in (0, 5) and set(failed) <= {"tracking.min_distance_to_target_m.*"}, stderr.decode()[-2000:]
    assert m["tracking"]["min_distance_to_target_m"]["s2"] > 0.9 * m["tracking"]["rho_m"]["s2"]
    assert measured == 24 and len(goals) >= 22  # one per 0.5 s (the fusion centre needs s2's pose first)
    assert np.all(np.diff(goals) == 0.5)
    # Every planned step is within v_max * dt = 6 cm of where s2 was (plus how far it lagged).
    assert np.median(steps) < 0.08
    assert m["robots"]["s2"]["distance_travelled_m"] > 0.5
    assert m["tracking"]["rms_error_second_half_m"] < 0.1
    assert processes_mentioning(str(out)) == []


TRACK = struct.Struct("<HHQddddd10dd")       # target, observations, tick, time_s, x, y, vx, vy, P (10), objective
T_TRACK = 9


def test_outside_fusion_centre_with_a_singular_covariance_is_counted_not_fatal(launch):
    """An outside fusion centre (s1) reports one good and one singular TRACK per period; the
    simulator scores the good ones, counts the others, and the run ends normally."""
    tracking = SCENARIOS.parent / "tracking" / "two_sensors.yaml"
    # The broken fusion centre breaks the scenario's tracking claims (expectations off: exit 0).
    proc, out = launch(tracking, "--duration", "5", "--set", "robots.s1.drive=external", "--set", "expect=[]",
                       "--set", f"robots.s1.agent.port={free_port()}", "--set", "runtime.external_wait_s=60")
    wait_for(lambda: (out / "endpoints.json").exists(), 60, "endpoints.json")
    agent = OutsideAgent(out, 1)
    recorder = agent.eps[("recorder", None)]
    sent = 0
    good = (0.01, 0, 0, 0, 0.01, 0, 0, 0.04, 0, 0.04)
    for mtype, data, addr in agent.datagrams(120):
        if mtype == T_MEASUREMENT:
            sensor, target, tick, t, flags, rng_m, bearing = MEASUREMENT.unpack_from(data, HEADER.size)
            if sensor == 1:
                for cov in (good, (0.0,) * 10):
                    agent.send(T_TRACK, TRACK.pack(target, 2, tick, t, 1.2, 1.2, 0.1, 0.0, *cov, 0.01), recorder)
                sent += 1
        elif mtype == T_SENSOR:
            robot, tick, t, left, right, n = SENSOR.unpack_from(data, HEADER.size)
            agent.command(tick, 0.0, 0.0)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr.decode()[-2000:]
    m = json.loads((out / "metrics.json").read_text())
    assert sent == 10
    assert m["tracking"]["tracks_rejected"] == sent and m["tracking"]["estimates"] == sent
    assert processes_mentioning(str(out)) == []


# Rules of docs/protocol.md section 6.1, each tested as an outside program sees it.
SHUTDOWN = struct.Struct("<BQ")              # reason, tick


def _outside_robot_run(launch, *extra):
    """external_robot.yaml with r0 as the outside program (a free port), returned bound."""
    proc, out = launch(SCENARIOS / "external_robot.yaml", "--duration", "20", "--set",
                       f"robots.r0.agent.port={free_port()}", *extra, progress=True)
    clock = SimClock(proc)
    wait_for(lambda: (out / "endpoints.json").exists(), 60, "endpoints.json")
    return proc, out, clock, OutsideAgent(out, 0)


def _wait_type(agent, mtype, timeout_s, hello=False):
    """Receive until a datagram of mtype arrives (sending HELLO every 0.2 s if asked); its body."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if hello:
            agent.send(T_HELLO, HELLO.pack(ROLE_AGENT, 0, agent.me[1], agent.session), agent.sim)
        try:
            data, _ = agent.sock.recvfrom(65536)
        except socket.timeout:
            continue
        if data[:4] == b"TBED" and HEADER.unpack_from(data)[2] == mtype:
            return data[HEADER.size:]
    raise AssertionError(f"no datagram of type {mtype} within {timeout_s} s")


def test_the_simulator_sends_start_again_if_a_hello_arrives_after_it(launch):
    proc, out, clock, agent = _outside_robot_run(launch, "--set", "robots.r1.drive=idle")
    _wait_type(agent, T_START, 120, hello=True)
    # As if that START had been lost: HELLO again, and START comes again.
    agent.send(T_HELLO, HELLO.pack(ROLE_AGENT, 0, agent.me[1], agent.session), agent.sim)
    _wait_type(agent, T_START, 30)
    agent.send(T_SHUTDOWN, SHUTDOWN.pack(2, 0), agent.sim)
    proc.wait(timeout=120)
    agent.sock.close()


def test_any_process_may_end_the_run_with_shutdown_reason_error(launch):
    proc, out, clock, agent = _outside_robot_run(launch, "--set", "robots.r1.drive=idle")
    _wait_type(agent, T_START, 120, hello=True)
    _wait_type(agent, T_SENSOR, 30)
    agent.send(T_SHUTDOWN, SHUTDOWN.pack(2, 0), agent.sim)
    body = _wait_type(agent, T_SHUTDOWN, 60)  # the simulator ends the run for everyone
    assert SHUTDOWN.unpack_from(body)[0] == 2
    assert proc.wait(timeout=120) == 3, clock.stderr_text()[-2000:]
    agent.sock.close()
    m = json.loads((out / "metrics.json").read_text())
    assert "agent r0 ended the run with SHUTDOWN (error)" in m["error"] and m["sim_time_s"] < 20


def test_a_handshake_timeout_ends_the_run_with_shutdown_reason_timeout(launch):
    # r1 is an outside program too, and never says HELLO; r0 (us) does, and is told why it ends.
    proc, out, clock, agent = _outside_robot_run(launch, "--set", "robots.r1.drive=external", "--set",
                                                 f"robots.r1.agent.port={free_port()}", "--set",
                                                 "runtime.external_wait_s=3")
    body = _wait_type(agent, T_SHUTDOWN, 120, hello=True)
    assert SHUTDOWN.unpack_from(body)[0] == 3
    assert proc.wait(timeout=120) == 3
    agent.sock.close()
