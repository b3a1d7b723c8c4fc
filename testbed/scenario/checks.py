"""Checks across fields of a scenario: what each field allows alone but the whole cannot run.

Every check returns problems as (path, message) pairs in the scenario's own names
(`robots[1].pose`), and all of them are collected: `testbed validate` reports every problem in
one pass. The checks run on `Parts`, the sections that validated on their own, so a scenario
with a bad field still has its other sections checked against each other (a check that needs
a section that failed is skipped; pydantic has already named that section's problem).

`advisories` are set-ups that are valid but probably not what was meant; a run prints them
among its warnings (and `--strict` fails on them).
"""

from __future__ import annotations

import ipaddress
import math
from dataclasses import dataclass, field

import numpy as np

from ..robot.footprint import footprint_m

Problem = tuple[str, str]


@dataclass
class Parts:
    """The sections of a scenario that validated; None (or missing entries) where one did not."""

    duration_s: float | None = None
    physics: object | None = None
    arena: object | None = None
    robots: dict[int, object] = field(default_factory=dict)   # index -> Robot
    obstacles: dict[int, object] = field(default_factory=dict)  # index -> Obstacle
    all_robots: bool = False      # every robot validated (checks over the whole list may run)
    all_obstacles: bool = False
    runtime: object | None = None
    mocap: object | None = None
    coverage: object | None = None
    tracking: object | None = None
    outputs: object | None = None
    slam: object | None = None

    @classmethod
    def of(cls, scn) -> "Parts":
        return cls(scn.duration_s, scn.physics, scn.arena, dict(enumerate(scn.robots)), dict(enumerate(scn.obstacles)),
                   True, True, scn.runtime, scn.mocap, scn.coverage, scn.tracking, scn.outputs, scn.slam)


def problems(p: Parts) -> list[Problem]:
    out: list[Problem] = []
    for check in (_ids, _timing, _per_robot, _drive_trains, _placement, _mocap, _coverage_pairs, _tracking, _slam,
                  _exposure, _inprocess):
        out.extend(check(p))
    return out


def advisories(scn) -> list[str]:
    out = []
    for where, host in _bound_hosts(Parts.of(scn)):
        if not _loopback(host):
            how = "signed" if scn.runtime.signing.enabled else "UNSIGNED: anyone who can reach them can drive the robots"
            out.append(f"{where} is {host}: the run's ports are reachable from other machines ({how})")
    nat = scn.mocap.natnet
    if nat.enabled and not _loopback(nat.host):
        out.append(f"mocap.natnet.host is {nat.host}: the robots' poses are streamed (NatNet, unauthenticated, read-only) "
                   f"to anyone who can reach it")
    if scn.coverage.enabled and not any(r.agent.kind == "coverage" and r.drive == "agent" for r in scn.robots):
        out.append("coverage.enabled is true but no robot runs the coverage controller: the coverage "
                   "figures score robots that do not try to cover")
    out.extend(_waypoints_outside(scn))
    return out


def _waypoints_outside(scn):
    """Waypoints (or a region of random ones) beyond the arena: valid, as an arena may be drawn
    smaller than the floor, but a robot driving out of the covered area is seldom what was meant."""
    from ..control.waypoint import WaypointParams
    w, h = scn.arena.size_m
    arena = f"the arena [0, {w:g}] x [0, {h:g}] m"
    for k, r in enumerate(scn.robots):
        params = r.agent.controller_params
        # A robot not driven by its agent block never starts that controller.
        if r.drive not in ("agent", "external") or not isinstance(params, WaypointParams):
            continue
        where = f"robots[{k}].agent.params"
        for i, (x, y) in enumerate(params.waypoints or ()):
            if not (0 <= x <= w and 0 <= y <= h):
                yield (f"{where}.waypoints[{i}] is ({x:g}, {y:g}), outside {arena}: "
                       f"robot {r.id!r} drives out of the arena to reach it")
        if params.region is not None:
            x0, x1, y0, y1 = params.region
            if x0 < 0 or x1 > w or y0 < 0 or y1 > h:
                yield (f"{where}.region [{x0:g}, {x1:g}, {y0:g}, {y1:g}] reaches outside {arena}: "
                       f"robot {r.id!r} drives out of the arena to the random waypoints drawn there")


# ---------------------------------------------------------------- the checks

def _ids(p: Parts):
    if p.all_robots:
        if not p.robots:
            yield "robots", "expected at least one robot, got an empty list"
        if len(p.robots) > 256:
            yield "robots", f"at most 256 robots, got {len(p.robots)}"
    yield from _unique(p.robots, "robots")
    yield from _unique(p.obstacles, "obstacles")


def _unique(items: dict, where: str):
    seen: dict[str, int] = {}
    for k, item in sorted(items.items()):
        if item.id in seen:
            yield f"{where}[{k}].id", f"duplicate id {item.id!r} (also {where}[{seen[item.id]}])"
        else:
            seen[item.id] = k


def _timing(p: Parts):
    if p.physics is None:
        return
    hz = p.physics.control_hz
    if p.duration_s is not None and p.duration_s * hz < 1 - 1e-9:
        yield "duration_s", f"{p.duration_s} s is shorter than one control tick (1/{hz} s)"
    if p.outputs is not None and p.outputs.record_hz > hz:
        yield "outputs.record_hz", f"{p.outputs.record_hz} must not exceed physics.control_hz ({hz})"
    for k, r in p.robots.items():
        if r.drive == "agent" and r.agent.settle_s * hz < 10 - 1e-9:
            # The gyro zero is averaged over the middle of the stand-still: it needs samples.
            yield (f"robots[{k}].agent.settle_s",
                   f"{r.agent.settle_s} s is shorter than 10 control periods ({10 / hz:g} s), too short to calibrate the gyro")
        if r.agent.share_hz > hz:
            yield f"robots[{k}].agent.share_hz", f"{r.agent.share_hz} must not exceed physics.control_hz ({hz})"


def _per_robot(p: Parts):
    for k, r in p.robots.items():
        if r.drive == "external" and r.agent.port == 0 and not r.agent.command:
            # With a command the run starts the program, which finds its port in endpoints.json.
            yield f"robots[{k}].agent.port", "an external agent needs a fixed port (or an agent.command), got 0"
        if r.agent.command and r.drive != "external":
            yield f"robots[{k}].agent.command", f"a command starts an outside program for drive: external, this robot has drive: {r.drive}"
        if r.script and r.drive != "script":
            yield f"robots[{k}].script", f"a script only drives a robot with drive: script, this one has drive: {r.drive}"


#: The drive train of each robot model: the simulator builds one per world (its firmware, torque
#: layout and geometry are read once, from the first robot).
DRIVE_TRAINS = {"robot": "four-wheel skid-steer", "target": "four-wheel skid-steer", "gritsbot": "two-wheel differential"}


def _drive_trains(p: Parts):
    first = None
    for k, r in sorted(p.robots.items()):
        if first is None:
            first = k
        elif DRIVE_TRAINS[r.urdf] != DRIVE_TRAINS[p.robots[first].urdf]:
            yield (f"robots[{k}].urdf", f"{r.urdf!r} ({DRIVE_TRAINS[r.urdf]}) cannot share a scenario with "
                   f"robots[{first}].urdf {p.robots[first].urdf!r} ({DRIVE_TRAINS[p.robots[first].urdf]}): "
                   f"every robot of a run has one drive train and geometry; gritsbot does not mix with robot or target")


def _placement(p: Parts):
    """Start poses: every robot's footprint inside the arena, clear of the others and of obstacles."""
    boxes = {k: _Box(r.pose, footprint_m(r.urdf)) for k, r in p.robots.items()}
    if p.arena is not None:
        w, h = p.arena.size_m
        for k, b in boxes.items():
            c = b.corners()
            if c[:, 0].min() < 0 or c[:, 0].max() > w or c[:, 1].min() < 0 or c[:, 1].max() > h:
                yield (f"robots[{k}].pose", f"robot {p.robots[k].id!r} at {_xy(b.centre)} does not fit inside the "
                       f"arena [0, {w:g}] x [0, {h:g}] m (footprint {b.size[0]:.2f} x {b.size[1]:.2f} m)")
    ks = sorted(boxes)
    for a, i in enumerate(ks):
        for j in ks[a + 1:]:
            if boxes[i].overlaps(boxes[j]):
                gap = float(np.hypot(*(boxes[i].centre - boxes[j].centre)))
                yield (f"robots[{j}].pose", f"robot {p.robots[j].id!r} overlaps robot {p.robots[i].id!r} "
                       f"(robots[{i}]) at the start: centres {gap:.2f} m apart")
    for k, b in boxes.items():
        for m, o in sorted(p.obstacles.items()):
            if b.distance_to(np.array(o.position_m)) < o.radius_m:
                yield (f"robots[{k}].pose", f"robot {p.robots[k].id!r} at {_xy(b.centre)} overlaps obstacle {o.id!r} "
                       f"(obstacles[{m}], radius {o.radius_m:g} m at {_xy(o.position_m)})")


def _mocap(p: Parts):
    if p.mocap is None or not p.all_robots:
        return
    ids = {r.id for r in p.robots.values()}
    for k, f in enumerate(p.mocap.link_faults):
        if f.robot not in ids:
            yield f"mocap.link_faults[{k}].robot", f"no robot {f.robot!r}"
    for k, c in enumerate(p.mocap.corruptions):
        for rid in c.robots:
            if rid not in ids:
                yield f"mocap.corruptions[{k}].robots", f"no robot {rid!r}"


def _coverage_pairs(p: Parts):
    if not p.all_robots:
        return
    ids = {r.id for r in p.robots.values()}
    obstacle_ids = {o.id for o in p.obstacles.values()}
    for k, r in p.robots.items():
        if r.agent.kind != "coverage":
            continue
        for rid in r.agent.params.get("pairs", {}) or {}:
            if rid not in ids or rid == r.id:
                yield f"robots[{k}].agent.params.pairs.{rid}", f"no other robot {rid!r}"
        if p.all_obstacles:
            for oid in r.agent.params.get("obstacle_pairs", {}) or {}:
                if oid not in obstacle_ids:
                    yield f"robots[{k}].agent.params.obstacle_pairs.{oid}", f"no obstacle {oid!r}"


def _tracking(p: Parts):
    tr = p.tracking
    if tr is None or not tr.enabled or not p.all_robots:
        return
    robots = [p.robots[k] for k in sorted(p.robots)]
    ids = [r.id for r in robots]
    targets = [r.id for r in robots if r.role == "target"]
    sensors = [k for k, r in enumerate(robots) if r.role == "sensor"]
    if tr.target is None and len(targets) != 1:
        yield "tracking.target", f"name the tracked robot (robots with role target: {targets})"
    elif tr.target is not None and tr.target not in ids:
        yield "tracking.target", f"no robot {tr.target!r}"
    elif tr.target is not None and robots[ids.index(tr.target)].role != "target":
        yield "tracking.target", f"{tr.target!r} must have role target"
    if not sensors:
        yield "tracking", "no robot with role sensor"
        return
    sensor_ids = [robots[k].id for k in sensors]
    if tr.fusion is not None and tr.fusion not in sensor_ids:
        yield "tracking.fusion", f"{tr.fusion!r} is not a sensor robot ({sensor_ids})"
    for k in sensors:
        r = robots[k]
        if r.drive not in ("agent", "external"):
            yield f"robots[{k}].drive", f"a sensor robot in a tracking run needs drive agent or external, got {r.drive!r}"
        if r.drive == "agent" and (r.agent.kind != "waypoint" or r.agent.params.get("goals") != "messages"):
            yield (f"robots[{k}].agent", "a sensor robot drives to the fusion centre's goals: "
                   "controller waypoint with params.goals: messages")
        if "v_max_mps" in r.agent.params:
            yield (f"robots[{k}].agent.params.v_max_mps",
                   f"a sensor's speed limit is robots[{k}].tracking.v_max_mps (the planner uses it too)")
    if p.physics is not None:
        ticks = tr.period_s * p.physics.control_hz
        if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
            yield "tracking.period_s", f"{tr.period_s} s is not a whole number of control periods (1/{p.physics.control_hz} s)"


#: The largest tree (|Gamma|^N0 sequences) a multistep decision may search: about a second.
SLAM_MAX_SEQUENCES = 200_000


def _slam(p: Parts):
    sl = p.slam
    if sl is None:
        return
    slam_robots = [k for k, r in sorted(p.robots.items()) if r.agent.kind == "slam"]
    if not sl.enabled:
        for k in slam_robots:
            yield f"robots[{k}].agent.controller", "the slam controller needs slam.enabled: true (its beacons and planner)"
        return
    if p.all_robots and not slam_robots:
        yield "slam", "no robot runs the slam controller (agent.controller: slam, drive: agent or external)"
    for k in slam_robots[1:]:
        yield f"robots[{k}].agent.controller", f"only one robot may run the slam controller (also robots[{slam_robots[0]}])"
    for k in slam_robots[:1]:
        r = p.robots[k]
        if r.drive not in ("agent", "external"):
            yield f"robots[{k}].drive", f"the SLAM robot needs drive agent or external, got {r.drive!r}"
        if sl.speed_mps > r.model.firmware.v_max_mps:
            yield "slam.speed_mps", (f"{sl.speed_mps} m/s is above the SLAM robot's firmware limit "
                                     f"robots[{k}].model.firmware.v_max_mps ({r.model.firmware.v_max_mps} m/s)")
    if not sl.beacons:
        yield "slam.beacons", "expected at least one beacon"
    seen: dict[str, int] = {}
    for k, b in enumerate(sl.beacons):
        if b.id in seen:
            yield f"slam.beacons[{k}].id", f"duplicate id {b.id!r} (also slam.beacons[{seen[b.id]}])"
        seen.setdefault(b.id, k)
        if p.arena is not None:
            w, h = p.arena.size_m
            x, y = b.position_m
            if not (0 <= x <= w and 0 <= y <= h):
                yield f"slam.beacons[{k}].position_m", f"beacon {b.id!r} at {_xy(b.position_m)} is outside the arena [0, {w:g}] x [0, {h:g}] m"
    if p.physics is None:
        return
    hz = p.physics.control_hz
    ticks = sl.period_s * hz
    if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
        yield "slam.period_s", f"{sl.period_s} s is not a whole number of control periods (1/{hz} s)"
        return
    if sl.planner != "multistep":
        return
    n0 = sl.horizon_steps
    where = "slam.horizon_steps"
    if n0 is None and p.duration_s is not None and slam_robots:
        from ..slam.schedule import SlamSchedule
        n0 = max(1, SlamSchedule.of(p.duration_s, p.robots[slam_robots[0]].agent.settle_s, sl.period_s, hz).steps)
        where = "slam.horizon_steps (null: to the end of the run)"
    if n0 is not None and len(sl.turn_rates_radps) ** n0 > SLAM_MAX_SEQUENCES:
        yield where, (f"{len(sl.turn_rates_radps)} turn rates over {n0} steps are {len(sl.turn_rates_radps) ** n0} "
                      f"sequences per decision, above {SLAM_MAX_SEQUENCES}: shorten the horizon")


# ---------------------------------------------------------------- geometry

def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _bound_hosts(p: Parts):
    """(path, host) of every address a process of the run binds."""
    if p.runtime is not None:
        yield "runtime.host", p.runtime.host
    for k, r in sorted(p.robots.items()):
        if r.drive in ("agent", "external"):
            yield f"robots[{k}].agent.host", r.agent.host


def _exposure(p: Parts):
    """Binding beyond loopback without signing hands the robots to the network: refused unless
    the scenario says it means it."""
    if p.runtime is None or p.runtime.signing.enabled or p.runtime.allow_unsigned_exposure:
        return
    for where, host in _bound_hosts(p):
        if not _loopback(host):
            yield where, (f"{host} is not a loopback address and the run does not sign its datagrams: set "
                          f"runtime.signing.enabled: true (or runtime.allow_unsigned_exposure: true to accept the risk)")


def _inprocess(p: Parts):
    """An in-process run has no processes and no wire: what needs either cannot be asked of it."""
    rt = p.runtime
    if rt is None or rt.transport != "inprocess":
        return
    why = "runtime.transport inprocess runs every node inside the simulator's process, without sockets"
    if rt.clock != "lockstep":
        yield "runtime.clock", f"{rt.clock}: {why}; it is lockstep only (realtime pacing needs processes of their own)"
    if rt.signing.enabled:
        yield "runtime.signing.enabled", f"true: {why}, so there is no datagram on a wire to sign"
    for k, r in sorted(p.robots.items()):
        if r.drive == "external":
            yield f"robots[{k}].drive", f"external: {why}, so no outside program can drive a robot; use transport udp"
    if p.mocap is not None:
        if p.mocap.extra_destinations:
            yield "mocap.extra_destinations", f"{list(p.mocap.extra_destinations)}: {why}; use transport udp"
        if p.mocap.natnet.enabled:
            yield "mocap.natnet.enabled", f"true: {why}, so no NatNet client can connect; use transport udp"


def _xy(v) -> str:
    return f"({v[0]:.2f}, {v[1]:.2f})"


class _Box:
    """A robot's footprint at a pose: an oriented rectangle."""

    def __init__(self, pose, size):
        self.centre = np.array(pose[:2], dtype=float)
        self.size = size
        c, s = math.cos(pose[2]), math.sin(pose[2])
        self.axes = np.array([[c, s], [-s, c]])  # rows: body x and y in the arena frame
        self.half = np.array(size) / 2

    def corners(self) -> np.ndarray:
        signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
        return self.centre + (signs * self.half) @ self.axes

    def overlaps(self, other: "_Box") -> bool:
        """Separating-axis test of two rectangles (touching counts as apart)."""
        d = other.centre - self.centre
        for axis in (*self.axes, *other.axes):
            r_a = np.sum(self.half * np.abs(self.axes @ axis))
            r_b = np.sum(other.half * np.abs(other.axes @ axis))
            if abs(d @ axis) >= r_a + r_b:
                return False
        return True

    def distance_to(self, point) -> float:
        """Distance from a point to the rectangle (0 inside)."""
        local = self.axes @ (np.asarray(point, dtype=float) - self.centre)
        outside = np.maximum(np.abs(local) - self.half, 0.0)
        return float(np.hypot(*outside))
