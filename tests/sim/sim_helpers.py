"""Helpers for driving one simulated robot in tests."""

import numpy as np

from testbed.scenario import validate_scenario


# The drive tests are about an open floor: the robot starts in the middle of a large arena, and
# poses given to and read back from these helpers are relative to that start point.
ORIGIN = np.array([10.0, 10.0])


def one_robot(model=None, obstacles=(), pose=(0.0, 0.0, 0.0), **top):
    x, y, yaw = pose
    placed = [{**o, "position_m": list(np.asarray(o["position_m"]) + ORIGIN)} for o in obstacles]
    data = {"arena": {"size_m": [20.0, 20.0]},
            "robots": [{"id": "r0", "pose": [x + ORIGIN[0], y + ORIGIN[1], yaw], "model": model or {}}],
            "obstacles": placed, **top}
    return validate_scenario(data)


def local(pose):
    """[x, y, yaw] relative to the helpers' start point."""
    return np.array([pose[0] - ORIGIN[0], pose[1] - ORIGIN[1], pose[2]])


def drive(sim, v, w, seconds, robot=0):
    """Command (v, w) every tick for `seconds`; return the list of TickStates."""
    states = []
    for _ in range(int(round(seconds * sim.scn.physics.control_hz))):
        sim.set_command(robot, v, w)
        states.append(sim.step_tick())
    return states


def coast(sim, seconds):
    """Step without sending any command (the watchdog's business)."""
    return [sim.step_tick() for _ in range(int(round(seconds * sim.scn.physics.control_hz)))]


def forward_speed(st, i=0):
    vx, vy, _ = st.velocity[i]
    yaw = st.pose[i, 2]
    return vx * np.cos(yaw) + vy * np.sin(yaw)


