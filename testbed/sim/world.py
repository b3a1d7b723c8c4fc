"""Build a PyBullet world from a scenario: ground, obstacles, robots with their drive train.

Every PyBullet call names its client, so several worlds can live in one process (tests, the
benchmark) and none needs a GUI.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..scenario.schema import Scenario

ASSETS = Path(__file__).resolve().parents[2] / "assets" / "urdf"
URDF_FILES = {"robot": ASSETS / "robot.urdf", "target": ASSETS / "target.urdf", "gritsbot": ASSETS / "gritsbot.urdf"}
OBSTACLE_URDF = ASSETS / "obstacle_cylinder.urdf"
OBSTACLE_URDF_RADIUS_M = 0.10
BEACON_POST_RADIUS_M = 0.02   # a SLAM beacon's post: thin and 0.4 m tall
BEACON_POST_HEIGHT_M = 0.4
WHEEL_JOINTS = ("wheel_front_left_joint", "wheel_rear_left_joint", "wheel_front_right_joint", "wheel_rear_right_joint")
# A differential-drive robot (gritsbot.urdf): one wheel per motor, and ball casters.
DIFF_DRIVE_JOINTS = ("wheel_left_joint", "wheel_right_joint")
CASTER_PREFIX = "caster_"
# A ball caster rolls freely in any direction: modelled as a frictionless contact, it carries its
# share of the weight and neither steers nor brakes the robot.
CASTER_FRICTION = 0.0


def import_pybullet():
    """Import pybullet without its build banner on stdout (it would corrupt JSON output)."""
    import ctypes

    sys.stdout.flush()
    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        fd = os.dup(1)
        try:
            os.dup2(null.fileno(), 1)  # the banner is printed by C code, below Python's sys.stdout
            import pybullet
            ctypes.CDLL(None).fflush(None)  # C stdio buffers it: flush it into /dev/null
        finally:
            os.dup2(fd, 1)
            os.close(fd)
    return pybullet


p = import_pybullet()


@dataclass(frozen=True)
class RobotGeometry:
    """Geometry read from the URDF (the one source the simulator and controllers share)."""

    wheel_radius_m: float
    track_width_m: float        # geometric: distance between left and right wheel centres
    wheelbase_m: float
    mass_kg: float
    footprint_m: tuple[float, float]  # outer extent [length, width] of chassis and wheels
    plate_corners_body_m: np.ndarray  # (4, 3) fiducial-plate top corners in the base frame


@dataclass
class World:
    """Handles of one built world."""

    client: int
    ground: int
    robots: list[int]
    obstacles: list[int]
    wheel_joints: list[list[int]]  # per robot: joint indices in WHEEL_JOINTS (or DIFF_DRIVE_JOINTS) order
    geometry: RobotGeometry
    body_names: dict[int, str]   # body id -> robot or obstacle id
    beacons: list[int] = field(default_factory=list)  # SLAM beacon posts (visual only)
    walls: list[int] = field(default_factory=list)    # arena walls (arena.walls), in WALL_IDS order

    def close(self) -> None:
        if p.isConnected(self.client):
            p.disconnect(self.client)


def build_world(scn: Scenario) -> World:
    """Create a headless PyBullet world for the scenario."""
    cid = p.connect(p.DIRECT)
    ph = scn.physics
    p.setGravity(0, 0, -ph.gravity_mps2, physicsClientId=cid)
    p.setPhysicsEngineParameter(
        fixedTimeStep=1.0 / ph.hz, numSolverIterations=ph.solver_iterations,
        enableConeFriction=int(ph.cone_friction), deterministicOverlappingPairs=1, physicsClientId=cid,
    )
    ground = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
    p.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=cid)
    names: dict[int, str] = {}

    obstacles = []
    for ob in scn.obstacles:
        scale = ob.radius_m / OBSTACLE_URDF_RADIUS_M
        bid = p.loadURDF(str(OBSTACLE_URDF), [ob.position_m[0], ob.position_m[1], 0.0], useFixedBase=True,
                         globalScaling=scale, physicsClientId=cid)
        obstacles.append(bid)
        names[bid] = ob.id

    walls = _walls(scn, cid) if scn.arena.walls else []
    for k, w in enumerate(walls):
        names[w] = WALL_IDS[k]

    robots, wheel_joints = [], []
    for r in scn.robots:
        x, y, yaw = r.pose
        orn = p.getQuaternionFromEuler([0, 0, yaw])
        # Implicit cylinders: without the flag PyBullet turns a collision cylinder (gritsbot's
        # chassis) into a convex mesh, whose extent read_geometry cannot read.
        bid = p.loadURDF(str(URDF_FILES[r.urdf]), [x, y, 0.0], orn,
                         flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_USE_IMPLICIT_CYLINDER, physicsClientId=cid)
        joints = _joint_indices(bid, cid)
        chained = WHEEL_JOINTS[0] in joints
        wj = [joints[n] for n in (WHEEL_JOINTS if chained else DIFF_DRIVE_JOINTS)]
        wheel_joints.append(wj)
        tr = r.model.traction
        for j in wj:
            # frictionAnchor: without it Bullet builds a rolling wheel's friction constraints
            # along the world x and y axes, solved independently (a pyramid); for a robot not
            # aligned with the world axes that pulls it sideways and turns it (4 cm over 1.2 m at
            # yaw 0.3 rad). Anchored contacts keep their friction frame and drive straight at any yaw.
            p.changeDynamics(bid, j, lateralFriction=tr.lateral_friction, anisotropicFriction=list(tr.anisotropic),
                             frictionAnchor=1, physicsClientId=cid)
        # Disable PyBullet's default velocity motors: otherwise they hold the wheels with a
        # large force and the motor's torque limit would be fiction.
        p.setJointMotorControlArray(bid, wj, p.VELOCITY_CONTROL, forces=[0.0] * len(wj), physicsClientId=cid)
        if chained:
            for a, b in ((wj[0], wj[1]), (wj[2], wj[3])):
                c = p.createConstraint(bid, a, bid, b, p.JOINT_GEAR, [0, 1, 0], [0, 0, 0], [0, 0, 0], physicsClientId=cid)
                # gearRatio -1 makes the two wheels turn the same way: the side's chain.
                p.changeConstraint(c, gearRatio=-1, maxForce=100, erp=0.2, physicsClientId=cid)
        for name, j in joints.items():
            if name.startswith(CASTER_PREFIX):
                p.changeDynamics(bid, j, lateralFriction=CASTER_FRICTION, rollingFriction=0.0, spinningFriction=0.0,
                                 physicsClientId=cid)
        robots.append(bid)
        names[bid] = r.id

    # The scenario checks allow only one drive train and chassis per world (robot and target
    # share theirs); the geometry is read from the first robot.
    if len({len(wj) for wj in wheel_joints}) > 1:
        raise ValueError("a world holds robots of one drive train: four-wheel (robot, target) or two-wheel (gritsbot)")
    geometry = read_geometry(robots[0], wheel_joints[0], cid)
    return World(cid, ground, robots, obstacles, wheel_joints, geometry, names, _beacon_posts(scn, cid), walls)


WALL_IDS = ("wall_x0", "wall_x1", "wall_y0", "wall_y1")
WALL_HEIGHT_M, WALL_THICKNESS_M = 0.3, 0.1


def _walls(scn: Scenario, cid: int) -> list[int]:
    """Four static boxes whose inner faces are the arena's edges (x = 0, x = W, y = 0, y = H),
    long enough to close the corners."""
    w, h = scn.arena.size_m
    t, z = WALL_THICKNESS_M, WALL_HEIGHT_M
    boxes = [((t / 2, h / 2 + t, z / 2), (-t / 2, h / 2)), ((t / 2, h / 2 + t, z / 2), (w + t / 2, h / 2)),
             ((w / 2 + t, t / 2, z / 2), (w / 2, -t / 2)), ((w / 2 + t, t / 2, z / 2), (w / 2, h + t / 2))]
    out = []
    for half, (x, y) in boxes:
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.6, 0.6, 0.6, 1.0], physicsClientId=cid)
        out.append(p.createMultiBody(0, shape, visual, [x, y, z / 2], physicsClientId=cid))
    return out


def _beacon_posts(scn: Scenario, cid: int) -> list[int]:
    """The SLAM beacons as thin posts with no collision shape: a point beacon is a landmark to
    measure, not an obstacle, and a robot that passes over one is not stopped by it."""
    if not scn.slam.enabled:
        return []
    shape = p.createVisualShape(p.GEOM_CYLINDER, radius=BEACON_POST_RADIUS_M, length=BEACON_POST_HEIGHT_M,
                                rgbaColor=[1.0, 0.85, 0.0, 1.0], physicsClientId=cid)
    return [p.createMultiBody(0, -1, shape, [b.position_m[0], b.position_m[1], BEACON_POST_HEIGHT_M / 2],
                              physicsClientId=cid) for b in scn.slam.beacons]


def _joint_indices(body: int, cid: int) -> dict[str, int]:
    return {p.getJointInfo(body, j, physicsClientId=cid)[1].decode(): j for j in range(p.getNumJoints(body, physicsClientId=cid))}


def read_geometry(body: int, wheel_joints: list[int], cid: int) -> RobotGeometry:
    """Read wheel radius, track, wheelbase, mass, footprint and plate corners from the loaded URDF.

    wheel_joints: four (WHEEL_JOINTS order) or two (DIFF_DRIVE_JOINTS order); a two-wheel robot's
    wheelbase is 0, its axle being one line."""
    radius = p.getCollisionShapeData(body, wheel_joints[0], physicsClientId=cid)[0][3][0]
    centres = np.array([p.getJointInfo(body, j, physicsClientId=cid)[14] for j in wheel_joints])
    if len(wheel_joints) == 4:
        track = float(centres[0, 1] - centres[2, 1])
        wheelbase = float(centres[0, 0] - centres[1, 0])
    else:
        track = float(centres[0, 1] - centres[1, 1])
        wheelbase = 0.0
    mass = sum(p.getDynamicsInfo(body, link, physicsClientId=cid)[0] for link in range(-1, p.getNumJoints(body, physicsClientId=cid)))
    shape = p.getCollisionShapeData(body, -1, physicsClientId=cid)[0]
    tyres = abs(track) + 2 * radius * 0.4  # a tyre is 0.8 of its radius wide (robot.urdf's 0.04 m)
    if shape[2] == p.GEOM_CYLINDER:  # dimensions (height, radius): a round chassis is as wide as long
        diameter = 2 * shape[3][1]
        length, width = max(diameter, abs(wheelbase) + 2 * radius), max(diameter, tyres)
    else:
        length, width = max(shape[3][0], wheelbase + 2 * radius), tyres
    joints = _joint_indices(body, cid)
    plate_link = joints["fiducial_joint"]
    info = p.getJointInfo(body, plate_link, physicsClientId=cid)
    # parentFramePos is relative to the parent's inertial frame; add the base COM offset back.
    com = p.getDynamicsInfo(body, -1, physicsClientId=cid)[3]
    plate_origin = np.array(info[14]) + np.array(com)
    size = p.getVisualShapeData(body, physicsClientId=cid)
    plate_dims = next(v[3] for v in size if v[1] == plate_link)
    hx, hy, hz = plate_dims[0] / 2, plate_dims[1] / 2, plate_dims[2] / 2
    corners = np.array([[hx, hy, hz], [-hx, hy, hz], [-hx, -hy, hz], [hx, -hy, hz]]) + plate_origin
    return RobotGeometry(float(radius), abs(track), abs(wheelbase), float(mass), (float(length), float(width)), corners)


def yaw_from_quaternion(q) -> float:
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
